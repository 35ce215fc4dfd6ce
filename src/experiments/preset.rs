//! A named, captioned experiment spec reproducing one figure.

use serde::{Deserialize, Serialize};

use super::ExperimentSpec;

/// A named, captioned spec reproducing one figure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
pub struct Preset {
    /// Stable id, e.g. `fig3-position`.
    pub id: String,
    /// The paper figure it reproduces or extends, e.g. `3`.
    pub figure: u32,
    /// True for the paper's own figures, false for the extra variants.
    pub paper: bool,
    /// The figure's caption (the paper's, for the paper's figures).
    pub caption: String,
    /// Name of the figure of `figures(result)` that shows it.
    pub figure_name: String,
    /// The spec, defaults filled in (the methods are every one that fits the rig).
    pub spec: ExperimentSpec,
}
