//! Running a spec: validation, the sweep, and the result with its provenance.

use super::real_reconstruction::run_real_reconstruction;
use super::reconstruction::run_reconstruction;
use super::result::SCHEMA_VERSION;
use super::sensitivity::run_sensitivity;
use super::{ExperimentError, ExperimentResult, ExperimentSpec, Progress};

/// Validates and runs an experiment, reporting progress and honouring cancellation.
///
/// Trials run in parallel on rayon's current pool; the result does not depend on the
/// number of threads.
///
/// # Errors
/// [`ExperimentError::InvalidSpec`] before any work, [`ExperimentError::Cancelled`] soon
/// after `progress.is_cancelled()` turns true, [`ExperimentError::NoVisiblePoint`] when
/// a custom rig and region share (almost) no visible point.
pub fn run(
    spec: &ExperimentSpec,
    progress: &dyn Progress,
) -> Result<ExperimentResult, ExperimentError> {
    spec.validate()?;
    let spec = spec.with_defaults();
    progress.set_total(spec.work());
    let result = match &spec {
        ExperimentSpec::Sensitivity(s) => {
            let series = run_sensitivity(s, progress)?;
            let n = s.noise;
            ExperimentResult {
                schema_version: SCHEMA_VERSION,
                trilab_version: env!("CARGO_PKG_VERSION").to_owned(),
                kind: spec.kind().to_owned(),
                seed: s.seed,
                metric: s.metric.id().to_owned(),
                unit: s.metric.unit().to_owned(),
                level_label: format!(
                    "noise level L (sigma_c = {} L, sigma_r = {} L deg, sigma_px = {} L px)",
                    n.position_sigma, n.rotation_sigma_deg, n.pixel_sigma_px
                ),
                configurations: s.configurations.iter().map(|r| r.name()).collect(),
                methods: s.methods.clone(),
                series,
                spec: spec.clone(),
            }
        }
        ExperimentSpec::SyntheticReconstruction(s) => ExperimentResult {
            schema_version: SCHEMA_VERSION,
            trilab_version: env!("CARGO_PKG_VERSION").to_owned(),
            kind: spec.kind().to_owned(),
            seed: s.seed,
            metric: "reconstruction".to_owned(),
            unit: "world units".to_owned(),
            level_label: "pixel noise sigma (px)".to_owned(),
            configurations: vec![s.rig.name()],
            methods: s.methods.clone(),
            series: run_reconstruction(s, progress)?,
            spec: spec.clone(),
        },
        ExperimentSpec::RealReconstruction(s) => {
            let series = run_real_reconstruction(s, progress)?;
            let mut configurations: Vec<String> =
                series.iter().map(|x| x.configuration.clone()).collect();
            configurations.dedup();
            ExperimentResult {
                schema_version: SCHEMA_VERSION,
                trilab_version: env!("CARGO_PKG_VERSION").to_owned(),
                kind: spec.kind().to_owned(),
                seed: s.seed,
                metric: "position".to_owned(),
                unit: "dataset units (metres)".to_owned(),
                level_label: format!(
                    "subset of {} views (0 = every run of every subset)",
                    s.views_per_subset
                ),
                configurations,
                methods: s.methods.clone(),
                series,
                spec: spec.clone(),
            }
        }
    };
    Ok(result)
}
