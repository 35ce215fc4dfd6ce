//! Every figure of an experiment result, or of a reconstruction evaluated against
//! ground-truth points, by name.

use serde::{Deserialize, Serialize};

use super::chart::DrawError;
use super::{lines, point_errors, real, runs, scene, summary};
use crate::experiments::{ExperimentResult, ExperimentSpec};
use crate::sfm::MethodResult;

/// One SVG figure of a result, named for `GET /v1/jobs/{id}/figures/{name}.svg`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Figure {
    /// Stable name: `sensitivity` for sensitivity sweeps; `scene`, `runs` and `summary`
    /// for reconstruction experiments; `point_errors` and `point_error_quantiles` for a
    /// reconstruction job with ground-truth points.
    pub name: String,
    pub svg: String,
    /// What the figure shows, in a sentence or two of plain text.
    #[serde(default)]
    pub caption: String,
}

/// Every figure of a result.
///
/// A figure whose drawing fails (not expected: the canvas sizes are fixed) is replaced by
/// an SVG that states the error, so a failure is visible rather than silently dropped.
pub fn figures(result: &ExperimentResult) -> Vec<Figure> {
    let drawn: Vec<(&str, Result<String, DrawError>)> = match &result.spec {
        ExperimentSpec::Sensitivity(_) => vec![("sensitivity", lines::sensitivity(result))],
        ExperimentSpec::SyntheticReconstruction(spec) => vec![
            ("scene", scene::scene(&spec.rig, &spec.points)),
            ("runs", runs::runs(result, spec.runs_shown)),
            ("summary", summary::summary(result)),
        ],
        ExperimentSpec::RealReconstruction(_) => vec![
            ("real_subsets", real::subsets(result)),
            ("real_summary", real::summary(result)),
        ],
    };
    named(drawn)
}

/// The figures of a calibrated reconstruction whose methods were evaluated against
/// ground-truth points: `point_errors` (statistics per method) and `point_error_quantiles`;
/// none when no method was evaluated.
pub fn reconstruction_figures(methods: &[MethodResult]) -> Vec<Figure> {
    if methods.iter().all(|m| m.evaluation.is_none()) {
        return Vec::new();
    }
    named(vec![
        ("point_errors", point_errors::statistics(methods)),
        ("point_error_quantiles", point_errors::quantiles(methods)),
    ])
}

/// The drawn figures, a failed one replaced by an SVG stating the error.
fn named(drawn: Vec<(&str, Result<String, DrawError>)>) -> Vec<Figure> {
    drawn
        .into_iter()
        .map(|(name, svg)| Figure {
            name: name.to_owned(),
            svg: svg.unwrap_or_else(|error| error_svg(&error.to_string())),
            caption: String::new(),
        })
        .collect()
}

fn error_svg(message: &str) -> String {
    let escaped = message
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;");
    format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"640\" height=\"40\">\
         <text x=\"10\" y=\"25\">figure failed: {escaped}</text></svg>"
    )
}
