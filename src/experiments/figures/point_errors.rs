//! The 3D point errors of one reconstruction after similarity alignment onto the
//! ground-truth points, per triangulation method: their distribution and their quantiles.

use super::boxplot::{self, Group};
use super::chart::{self, DrawError, ValueAxis};
use crate::sfm::{MethodResult, PointEvaluation};

/// Quantile steps of the quantile curves (`0, 1/STEPS, ..., 1`).
const STEPS: usize = 50;

const UNIT: &str = "3D error after similarity alignment (ground-truth units)";

/// The evaluated methods: id and evaluation.
fn evaluated(methods: &[MethodResult]) -> Vec<(String, &PointEvaluation)> {
    methods
        .iter()
        .filter_map(|m| Some((m.method.id().to_owned(), m.evaluation.as_ref()?)))
        .collect()
}

/// One box of the aligned point errors per method, untriangulated tracks counted as
/// failures.
pub fn statistics(methods: &[MethodResult], title: &str) -> Result<String, DrawError> {
    let evaluated = evaluated(methods);
    let groups: Vec<Group> = evaluated
        .iter()
        .map(|(id, e)| Group {
            method: id,
            values: &e.errors,
        })
        .collect();
    let tracks = evaluated.first().map_or(0, |(_, e)| e.errors.len());
    boxplot::figure(
        title,
        &format!("aligned point errors of the {tracks} tracks"),
        &groups,
        UNIT,
    )
}

/// Each method's error quantiles: the error below which a given fraction of its
/// triangulated tracks lie.
pub fn quantiles(methods: &[MethodResult], title: &str) -> Result<String, DrawError> {
    let curves: Vec<(String, Vec<(f64, f64)>)> = evaluated(methods)
        .into_iter()
        .map(|(id, e)| (id, quantile_curve(&e.errors)))
        .collect();
    let axis = ValueAxis::of(curves.iter().flat_map(|(_, c)| c.iter().map(|p| p.1)));
    let ids: Vec<String> = curves.iter().map(|(id, _)| id.clone()).collect();
    chart::svg((1000, 500), |root| {
        let body = chart::titled(root, title)?;
        let data = chart::with_legend(&body, &chart::method_entries(&ids))?;
        let mut chart = chart::axes(
            &data,
            "aligned point error quantiles",
            0.0..1.0,
            axis.range.clone(),
        )?;
        let mut mesh = chart::mesh(&mut chart);
        mesh.x_desc("fraction of the triangulated tracks")
            .y_desc(axis.desc(UNIT));
        axis.apply(&mut mesh, true);
        mesh.draw()?;
        chart::log_ticks(&data, &mut chart, &axis, true)?;
        for (id, curve) in &curves {
            let points: Vec<(f64, f64)> = curve
                .iter()
                .filter(|(_, e)| !axis.log || *e > 0.0)
                .map(|&(q, e)| (q, axis.map(e)))
                .collect();
            chart::method_line(&mut chart, id, &points, 2, 2.5)?;
        }
        Ok(())
    })
}

/// `(q, error quantile q)` for `q = 0, 1/STEPS, ..., 1` over the tracks with an error
/// (nearest rank); empty when none has one.
fn quantile_curve(errors: &[Option<f64>]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<f64> = errors.iter().flatten().copied().collect();
    if sorted.is_empty() {
        return Vec::new();
    }
    sorted.sort_by(f64::total_cmp);
    let last = sorted.len() - 1;
    (0..=STEPS)
        .map(|k| {
            let q = k as f64 / STEPS as f64;
            (q, sorted[(q * last as f64).round() as usize])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_run_from_the_smallest_to_the_largest_error() {
        let errors: Vec<Option<f64>> = (0..=100)
            .rev()
            .map(|i| (i % 10 != 3).then_some(f64::from(i)))
            .collect();
        let curve = quantile_curve(&errors);
        assert_eq!(curve.len(), STEPS + 1);
        assert_eq!(curve[0], (0.0, 0.0));
        assert_eq!(curve[STEPS], (1.0, 100.0));
        assert!(curve.windows(2).all(|w| w[0].1 <= w[1].1), "{curve:?}");
        // 91 of the 101 errors are present; the median one is the 46th smallest.
        let present: Vec<f64> = (0..=100).filter(|i| i % 10 != 3).map(f64::from).collect();
        assert_eq!(curve[STEPS / 2].1, present[45]);
        assert!(quantile_curve(&[None, None]).is_empty());
    }
}
