use nalgebra::{Vector2, Vector3};

use super::{Method, Optimality, TriangulationError, View};

/// What a method returns for one point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    /// The point in world coordinates.
    pub point: Vector3<f64>,
    /// `false` when an iterative method stopped at its iteration cap.
    pub converged: bool,
    /// How the point is known to be optimal, for the methods that report it.
    pub optimality: Option<Optimality>,
}

impl Estimate {
    pub fn converged(point: Vector3<f64>) -> Self {
        Self {
            point,
            converged: true,
            optimality: None,
        }
    }

    /// The estimate with its optimality attached.
    pub fn with_optimality(mut self, optimality: Optimality) -> Self {
        self.optimality = Some(optimality);
        self
    }
}

/// A triangulation method.
///
/// Implementors write [`Triangulator::estimate`], which may assume the view count is one
/// the method takes and every pixel is finite; callers use [`Triangulator::triangulate`],
/// which checks both first.
pub trait Triangulator {
    /// The method's stable identity.
    fn method(&self) -> Method;

    /// Triangulates from views already checked by [`Triangulator::triangulate`].
    fn estimate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError>;

    /// Checks the view count and the pixels, then estimates ([`checked_estimate`]).
    #[inline]
    fn triangulate(&self, views: &[View<'_>]) -> Result<Estimate, TriangulationError> {
        checked_estimate(self, views)
    }
}

/// What [`Triangulator::triangulate`] does unless a method overrides it: checks the view
/// count and the pixels, estimates, and rejects a non-finite point.
pub(crate) fn checked_estimate<T: Triangulator + ?Sized>(
    triangulator: &T,
    views: &[View<'_>],
) -> Result<Estimate, TriangulationError> {
    let method = triangulator.method();
    let expected = method.info().views;
    if !expected.accepts(views.len()) {
        return Err(TriangulationError::WrongViewCount {
            method,
            expected,
            got: views.len(),
        });
    }
    if let Some(view) = views.iter().position(|v| !finite_pixel(&v.pixel)) {
        return Err(TriangulationError::NonFiniteInput { view });
    }
    finite(triangulator.estimate(views)?)
}

/// Both coordinates of a pixel are finite.
pub(crate) fn finite_pixel(pixel: &Vector2<f64>) -> bool {
    pixel.x.is_finite() && pixel.y.is_finite()
}

/// The estimate if its point is finite, else [`TriangulationError::Degenerate`].
pub(crate) fn finite(estimate: Estimate) -> Result<Estimate, TriangulationError> {
    if estimate.point.iter().all(|x| x.is_finite()) {
        Ok(estimate)
    } else {
        Err(TriangulationError::Degenerate {
            reason: "the solution is not finite",
        })
    }
}
