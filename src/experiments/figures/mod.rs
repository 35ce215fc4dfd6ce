//! SVG figures of experiment results (plotters' SVG backend, no font files needed).
//!
//! Every method keeps its colour and marker across figures ([`style::method_style`]).

mod chart;
mod lines;
mod point_errors;
mod real;
mod render;
mod runs;
mod scene;
pub mod style;
mod summary;

pub use render::{Figure, figures, reconstruction_figures};
