//! Every figure of an experiment result, or of a reconstruction evaluated against
//! ground-truth points, by name, each with a caption.

use serde::{Deserialize, Serialize};

use super::chart::DrawError;
use super::{comparison, point_errors, real, runs, scene, summary, verdicts};
use crate::experiments::{ALL_SUBSETS, ExperimentResult, ExperimentSpec, presets};
use crate::sfm::MethodResult;

/// One SVG figure of a result, named for `GET /v1/jobs/{id}/figures/{name}.svg` (and
/// `.png`), with its caption.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Figure {
    /// Stable name: `sensitivity` for sensitivity sweeps; `scene`, `runs` and `summary`
    /// for reconstruction experiments; `real_subsets` and `real_summary` for real scenes;
    /// `point_errors` and `point_error_quantiles` for a reconstruction job with
    /// ground-truth points.
    pub name: String,
    pub svg: String,
    /// One or two plain-text sentences: what is drawn and, where methods are contrasted,
    /// the verdicts of the comparison module.
    #[serde(default)]
    pub caption: String,
}

/// The names of a result's figures: for each figure name, the id of the preset the result
/// is the run of (the one showing that figure, when several presets share the spec), else
/// the result's kind.
struct Titles {
    presets: Vec<(String, String)>,
    kind: String,
}

impl Titles {
    fn of(result: &ExperimentResult) -> Self {
        Self {
            presets: presets()
                .into_iter()
                .filter(|p| p.spec == result.spec)
                .map(|p| (p.figure_name, p.id))
                .collect(),
            kind: result.kind.replace('_', " "),
        }
    }

    /// `"<preset or kind>: <what>"` for the figure `figure`.
    fn title(&self, figure: &str, what: &str) -> String {
        let name = self
            .presets
            .iter()
            .find(|(f, _)| f == figure)
            .or(self.presets.first())
            .map_or(self.kind.as_str(), |(_, id)| id.as_str());
        format!("{name}: {what}")
    }
}

/// Every figure of a result.
///
/// A figure whose drawing fails (not expected: the canvas sizes are fixed) is replaced by
/// an SVG that states the error, so a failure is visible rather than silently dropped.
pub fn figures(result: &ExperimentResult) -> Vec<Figure> {
    let titles = Titles::of(result);
    let reference = verdicts::reference(result).unwrap_or_default();
    let verdict = |configurations: &[&str]| {
        verdicts::verdict_sentence(&verdicts::contrasts(result, configurations, reference))
    };
    let configurations: Vec<&str> = result.configurations.iter().map(String::as_str).collect();
    let drawn: Vec<(&str, Result<String, DrawError>, String)> = match &result.spec {
        ExperimentSpec::Sensitivity(_) => vec![(
            "sensitivity",
            comparison::sensitivity(
                result,
                &titles.title("sensitivity", &format!("{} error", result.metric)),
            ),
            format!(
                "Per configuration: each method's mean {} error against the noise level (left) \
                 and its paired relative difference to {reference} with a 95 % bootstrap band \
                 (right; above 0: a higher error than {reference}). {}",
                result.metric,
                verdict(&configurations)
            ),
        )],
        ExperimentSpec::SyntheticReconstruction(spec) => vec![
            (
                "scene",
                scene::scene(&spec.rig, &spec.points, &titles.title("scene", "scene")),
                "The cameras and the point region in the world, and the region's image in \
                 each camera."
                    .to_owned(),
            ),
            (
                "runs",
                runs::runs(result, spec.runs_shown, &titles.title("runs", "first runs")),
                format!(
                    "Mean and standard deviation of the aligned point errors of runs 1 to {}, \
                     per method.",
                    spec.runs_shown.max(1)
                ),
            ),
            (
                "summary",
                summary::summary(result, &titles.title("summary", "run means")),
                format!(
                    "The mean aligned point error of every run, one box per method (median, \
                     quartiles, whiskers at 1.5 IQR, outliers as circles, the mean as the \
                     method's marker). {}",
                    verdict(&configurations)
                ),
            ),
        ],
        ExperimentSpec::RealReconstruction(_) => vec![
            (
                "real_subsets",
                real::subsets(result, &titles.title("real_subsets", "per subset")),
                "Each method's mean position error per subset of views, the runs of a subset \
                 averaged."
                    .to_owned(),
            ),
            (
                "real_summary",
                real::summary(result, &titles.title("real_summary", "run means")),
                format!(
                    "The mean position error of every run over every subset of views, one box \
                     per method (median, quartiles, whiskers at 1.5 IQR, outliers as circles, \
                     the mean as the method's marker). {}",
                    verdict(&[ALL_SUBSETS])
                ),
            ),
        ],
    };
    named(drawn)
}

/// The figures of a calibrated reconstruction whose methods were evaluated against
/// ground-truth points: `point_errors` (one box per method) and `point_error_quantiles`;
/// none when no method was evaluated.
pub fn reconstruction_figures(methods: &[MethodResult]) -> Vec<Figure> {
    if methods.iter().all(|m| m.evaluation.is_none()) {
        return Vec::new();
    }
    named(vec![
        (
            "point_errors",
            point_errors::statistics(methods, "reconstruction: aligned point errors"),
            "The 3D error of every track after similarity alignment onto the ground truth, one \
             box per method (median, quartiles, whiskers at 1.5 IQR, outliers as circles, the \
             mean as the method's marker); untriangulated tracks are counted as failed."
                .to_owned(),
        ),
        (
            "point_error_quantiles",
            point_errors::quantiles(methods, "reconstruction: point error quantiles"),
            "The error below which each fraction of a method's triangulated tracks lies."
                .to_owned(),
        ),
    ])
}

/// The drawn figures, a failed one replaced by an SVG stating the error.
fn named(drawn: Vec<(&str, Result<String, DrawError>, String)>) -> Vec<Figure> {
    drawn
        .into_iter()
        .map(|(name, svg, caption)| Figure {
            name: name.to_owned(),
            svg: svg.unwrap_or_else(|error| error_svg(&error.to_string())),
            caption: caption.trim_end().to_owned(),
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
