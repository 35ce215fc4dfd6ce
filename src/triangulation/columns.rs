//! Point results stored column by column, for large batches: written to JSON and Arrow
//! without a vector per point.

use nalgebra::Matrix3;

use super::diagnostics::{Outcome, diagnosed_status, solve, view_diagnostics};
use super::{
    Method, Optimality, PointResult, Status, TriangulationError, TriangulationOptions, View,
    ViewDiagnostics, parallax_deg,
};

/// The results of a batch of points, column by column: what a `Vec<PointResult>` holds,
/// without a vector per point. The views of point `i` are entries
/// `view_offsets[i]..view_offsets[i + 1]` of the per-view columns.
///
/// `covariances` and `optimality` are empty while no point has one, and one entry per point
/// once some point has (the earlier ones `None`).
#[derive(Debug, Clone, PartialEq)]
pub struct PointColumns {
    pub positions: Vec<Option<[f64; 3]>>,
    pub statuses: Vec<Status>,
    /// One more than the points, starting at 0.
    pub view_offsets: Vec<usize>,
    pub reprojection_errors_px: Vec<Option<f64>>,
    pub angular_errors_deg: Vec<f64>,
    pub depths: Vec<f64>,
    pub parallax_deg: Vec<Option<f64>>,
    pub covariances: Vec<Option<Matrix3<f64>>>,
    pub optimality: Vec<Option<Optimality>>,
}

impl Default for PointColumns {
    fn default() -> Self {
        Self::with_capacity(0, 0)
    }
}

impl PointColumns {
    /// Room for `points` points of `views` views each.
    pub fn with_capacity(points: usize, views: usize) -> Self {
        let mut view_offsets = Vec::with_capacity(points + 1);
        view_offsets.push(0);
        Self {
            positions: Vec::with_capacity(points),
            statuses: Vec::with_capacity(points),
            view_offsets,
            reprojection_errors_px: Vec::with_capacity(points * views),
            angular_errors_deg: Vec::with_capacity(points * views),
            depths: Vec::with_capacity(points * views),
            parallax_deg: Vec::with_capacity(points),
            covariances: Vec::new(),
            optimality: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.statuses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.statuses.is_empty()
    }

    /// Appends one point's result.
    pub fn push(&mut self, result: &PointResult) {
        let before = self.len();
        self.positions
            .push(result.position.map(|p| [p.x, p.y, p.z]));
        self.statuses.push(result.status);
        for view in &result.views {
            self.reprojection_errors_px.push(view.reprojection_error_px);
            self.angular_errors_deg.push(view.angular_error_deg);
            self.depths.push(view.depth);
        }
        self.view_offsets.push(self.depths.len());
        self.parallax_deg.push(result.parallax_deg);
        sparse_push(&mut self.covariances, before, result.covariance);
        sparse_push(&mut self.optimality, before, result.optimality);
    }

    /// Triangulates one point with `method` and appends it with its diagnostics: what
    /// pushing [`super::triangulate_point`]'s result appends, without a vector per point.
    ///
    /// # Errors
    /// Those of [`super::triangulate_point`]; then nothing is appended.
    pub fn push_triangulated(
        &mut self,
        method: Method,
        views: &[View<'_>],
        options: &TriangulationOptions,
    ) -> Result<(), TriangulationError> {
        let before = self.len();
        let solved = match solve(method, views, options)? {
            Outcome::Positioned(solved) => solved,
            Outcome::Failed(status) => {
                self.positions.push(None);
                self.statuses.push(status);
                self.view_offsets.push(self.depths.len());
                self.parallax_deg.push(None);
                sparse_push(&mut self.covariances, before, None);
                sparse_push(&mut self.optimality, before, None);
                return Ok(());
            }
        };
        let point = &solved.point;
        let first_view = self.depths.len();
        for view in views {
            let diagnostics = view_diagnostics(view, point);
            self.reprojection_errors_px
                .push(diagnostics.reprojection_error_px);
            self.angular_errors_deg.push(diagnostics.angular_error_deg);
            self.depths.push(diagnostics.depth);
        }
        let parallax = parallax_deg(views, point);
        let depths = self.depths[first_view..].iter().copied();
        let status = solved.status(diagnosed_status(depths, parallax, options));
        self.positions.push(Some([point.x, point.y, point.z]));
        self.statuses.push(status);
        self.view_offsets.push(self.depths.len());
        self.parallax_deg.push(Some(parallax));
        sparse_push(&mut self.covariances, before, solved.covariance);
        sparse_push(&mut self.optimality, before, solved.optimality);
        Ok(())
    }

    /// Appends every point of `other`, in order.
    pub fn append(&mut self, other: &Self) {
        let (before, base) = (self.len(), self.depths.len());
        self.positions.extend_from_slice(&other.positions);
        self.statuses.extend_from_slice(&other.statuses);
        self.view_offsets
            .extend(other.view_offsets[1..].iter().map(|o| base + o));
        self.reprojection_errors_px
            .extend_from_slice(&other.reprojection_errors_px);
        self.angular_errors_deg
            .extend_from_slice(&other.angular_errors_deg);
        self.depths.extend_from_slice(&other.depths);
        self.parallax_deg.extend_from_slice(&other.parallax_deg);
        sparse_append(
            &mut self.covariances,
            before,
            &other.covariances,
            other.len(),
        );
        sparse_append(&mut self.optimality, before, &other.optimality, other.len());
    }

    /// The entries of point `i`'s views.
    pub fn views(&self, i: usize) -> std::ops::Range<usize> {
        self.view_offsets[i]..self.view_offsets[i + 1]
    }

    pub fn covariance(&self, i: usize) -> Option<Matrix3<f64>> {
        self.covariances.get(i).copied().flatten()
    }

    pub fn optimality(&self, i: usize) -> Option<Optimality> {
        self.optimality.get(i).copied().flatten()
    }

    /// Point `i` as a [`PointResult`].
    pub fn point(&self, i: usize) -> PointResult {
        PointResult {
            position: self.positions[i].map(Into::into),
            status: self.statuses[i],
            views: self
                .views(i)
                .map(|k| ViewDiagnostics {
                    reprojection_error_px: self.reprojection_errors_px[k],
                    angular_error_deg: self.angular_errors_deg[k],
                    depth: self.depths[k],
                })
                .collect(),
            parallax_deg: self.parallax_deg[i],
            covariance: self.covariance(i),
            optimality: self.optimality(i),
        }
    }
}

/// Pushes `value` as entry `index` of a column that stays empty while every value is `None`.
fn sparse_push<T: Copy>(column: &mut Vec<Option<T>>, index: usize, value: Option<T>) {
    if column.is_empty() && value.is_none() {
        return;
    }
    column.resize(index, None);
    column.push(value);
}

/// Appends `other` (of `len` points, empty while all are `None`) after `before` points.
fn sparse_append<T: Copy>(
    column: &mut Vec<Option<T>>,
    before: usize,
    other: &[Option<T>],
    len: usize,
) {
    if other.is_empty() {
        if !column.is_empty() {
            column.resize(before + len, None);
        }
        return;
    }
    column.resize(before, None);
    column.extend_from_slice(other);
}

impl FromIterator<PointResult> for PointColumns {
    fn from_iter<I: IntoIterator<Item = PointResult>>(results: I) -> Self {
        let results = results.into_iter();
        let mut columns = Self::with_capacity(results.size_hint().0, 2);
        for result in results {
            columns.push(&result);
        }
        columns
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::Vector3;

    use super::*;
    use crate::triangulation::Certificate;

    fn result(i: usize) -> PointResult {
        let x = i as f64;
        let positioned = !i.is_multiple_of(4);
        PointResult {
            position: positioned.then(|| Vector3::new(x, -x, 2.0 * x)),
            status: if positioned {
                Status::Ok
            } else {
                Status::Degenerate
            },
            views: if positioned {
                (0..2 + i % 3)
                    .map(|k| ViewDiagnostics {
                        reprojection_error_px: (k != 1).then_some(x + k as f64),
                        angular_error_deg: 0.5 * x,
                        depth: 3.0 + k as f64,
                    })
                    .collect()
            } else {
                Vec::new()
            },
            parallax_deg: positioned.then_some(x / 10.0),
            covariance: (i % 5 == 3).then(|| Matrix3::identity() * x),
            optimality: (i % 7 == 6).then_some(Optimality {
                certificate: Certificate::Certified,
                cost: x,
                gap: None,
                starts: Some(i),
                moved: Some(false),
            }),
        }
    }

    #[test]
    fn columns_give_back_every_point_pushed_or_appended() {
        let results: Vec<PointResult> = (0..40).map(result).collect();
        let whole: PointColumns = results.iter().cloned().collect();
        let mut parts = PointColumns::default();
        for chunk in [
            &results[..3],
            &results[3..3],
            &results[3..17],
            &results[17..],
        ] {
            parts.append(&chunk.iter().cloned().collect());
        }
        for columns in [&whole, &parts] {
            assert_eq!(columns.len(), results.len());
            for (i, expected) in results.iter().enumerate() {
                assert_eq!(&columns.point(i), expected, "point {i}");
            }
        }
        assert_eq!(whole, parts);
    }

    #[test]
    fn sparse_columns_stay_empty_until_some_point_has_a_value() {
        let plain: PointColumns = (0..3).map(result).collect();
        assert!(plain.covariances.is_empty() && plain.optimality.is_empty());
        let mut columns = plain.clone();
        columns.append(&(3..4).map(result).collect());
        assert_eq!(columns.covariances.len(), 4);
        assert!(columns.optimality.is_empty());
        columns.append(&plain);
        assert_eq!(columns.covariances.len(), 7);
    }
}
