//! Figures of experiment results: SVG (plotters' SVG backend) with a caption each, and
//! PNG rasterised from the SVG with a bundled font ([`figure_png`]).
//!
//! Every method keeps its colour and marker across figures ([`style::method_style`]).

mod boxplot;
mod chart;
mod comparison;
mod png;
mod point_errors;
mod real;
mod render;
mod runs;
mod scene;
pub mod style;
mod summary;
mod verdicts;

pub use boxplot::BoxStats;
pub use comparison::{LevelDifference, level_differences};
pub use png::{FigurePngError, PNG_SCALE, figure_png};
pub use render::{Figure, figures, reconstruction_figures};
pub use verdicts::{DEFAULT_REFERENCE, reference};
