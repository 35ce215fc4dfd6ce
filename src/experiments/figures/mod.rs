//! SVG figures of experiment results (plotters' SVG backend, no font files needed).
//!
//! Every method keeps its colour and marker across figures ([`style::method_style`]).

mod lines;
pub mod style;

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::ExperimentResult;

/// One SVG figure of a result, named for `GET /v1/jobs/{id}/figures/{name}.svg`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Figure {
    /// Stable name: `sensitivity` for sensitivity sweeps.
    pub name: String,
    pub svg: String,
}

/// Errors of the drawing backend (none are expected with the fixed canvas sizes).
pub(crate) type DrawError = Box<dyn std::error::Error + Send + Sync>;

/// Every figure of a result.
///
/// A figure whose drawing fails (not expected: the canvas sizes are fixed) is replaced by
/// an SVG that states the error, so a failure is visible rather than silently dropped.
pub fn figures(result: &ExperimentResult) -> Vec<Figure> {
    let drawn: Vec<(&str, Result<String, DrawError>)> = match result.kind.as_str() {
        "sensitivity" => vec![("sensitivity", lines::sensitivity(result))],
        _ => Vec::new(),
    };
    drawn
        .into_iter()
        .map(|(name, svg)| Figure {
            name: name.to_owned(),
            svg: svg.unwrap_or_else(|error| error_svg(&error.to_string())),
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
