use super::{TriangulationError, View};

/// Two centres closer than this, relative to their distance from the world origin, coincide.
pub(crate) const COINCIDENT_CENTRES: f64 = 1e-12;

/// The error for views that all share one centre.
pub(crate) const COINCIDENT: TriangulationError = TriangulationError::Degenerate {
    reason: "coincident camera centres",
};

/// Checks that the views do not all share one centre: some `|c_i - c_0| > 1e-12 max_i |c_i|`
/// (exactly `c_i != c_0` when every centre is the origin).
///
/// # Errors
/// [`TriangulationError::Degenerate`] when every centre coincides: no baseline, so no depth.
pub(crate) fn check_distinct_centres(views: &[View<'_>]) -> Result<(), TriangulationError> {
    // Squared norms: no square roots on the hot path.
    let c0 = views[0].camera.center();
    let mut scale = views[0].camera.center_norm_squared();
    let mut spread: f64 = 0.0;
    for view in &views[1..] {
        let c = view.camera.center();
        scale = scale.max(view.camera.center_norm_squared());
        spread = spread.max((c - c0).norm_squared());
    }
    if spread > COINCIDENT_CENTRES * COINCIDENT_CENTRES * scale {
        Ok(())
    } else {
        Err(COINCIDENT)
    }
}
