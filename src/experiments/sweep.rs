//! An experiment ready to run: its work units (trials or runs) in one flat order, each
//! kind's trial, the outcomes of consecutive units ([`Outcomes`], what a shard stores) and
//! the result with its provenance.
//!
//! Work unit `u` of a spec is the trial or run whose random stream is
//! [`trial_rng`](super::trial_rng)`(seed, c, l, t)`:
//! - sensitivity: `c = u / (levels * trials)`, `l = u / trials % levels`, `t = u % trials`;
//! - synthetic_reconstruction: `(0, 0, u)`;
//! - real_reconstruction: `c = u / runs` (the subset), `l = 0`, `t = u % runs`.
//!
//! A unit's outcome therefore depends on the spec and `u` only, whoever runs it and in
//! whichever order; [`super::run`] and the shards of [`super::shard`] share this code.

use std::ops::Range;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::real_reconstruction::RealReconstructionSweep;
use super::reconstruction::ReconstructionSweep;
use super::result::SCHEMA_VERSION;
use super::sensitivity::SensitivitySweep;
use super::{
    ExperimentError, ExperimentResult, ExperimentSpec, Progress, RealReconstructionSpec,
    ReconstructionRun, ReconstructionSpec, SensitivitySpec, adjusted_id,
};
use crate::datasets::DatasetSource;
use crate::sfm::ReconstructionOptions;

/// The outcomes of consecutive work units, each with one entry per method of the spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcomes {
    /// sensitivity: every method's error (`null` = failed).
    Values(Vec<Vec<Option<f64>>>),
    /// synthetic_reconstruction and real_reconstruction: every method's point errors and
    /// the pose quality of each run.
    Runs(Vec<ReconstructionRun>),
}

impl Outcomes {
    /// Number of units.
    pub fn len(&self) -> usize {
        match self {
            Outcomes::Values(v) => v.len(),
            Outcomes::Runs(r) => r.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The variant's name, as serialised.
    pub fn name(&self) -> &'static str {
        match self {
            Outcomes::Values(_) => "values",
            Outcomes::Runs(_) => "runs",
        }
    }

    /// Index and method count of the first unit whose method count is not `methods`.
    pub(super) fn misfit(&self, methods: usize) -> Option<(usize, usize)> {
        let widths: Vec<usize> = match self {
            Outcomes::Values(v) => v.iter().map(Vec::len).collect(),
            Outcomes::Runs(r) => r.iter().map(|run| run.methods.len()).collect(),
        };
        widths.into_iter().enumerate().find(|&(_, w)| w != methods)
    }

    /// Appends `other`, which must be of the same variant.
    pub(super) fn append(&mut self, other: Outcomes) -> Result<(), Outcomes> {
        match (self, other) {
            (Outcomes::Values(a), Outcomes::Values(b)) => a.extend(b),
            (Outcomes::Runs(a), Outcomes::Runs(b)) => a.extend(b),
            (_, other) => return Err(other),
        }
        Ok(())
    }
}

/// A validated spec with its defaults filled in, with what its trials need prepared once
/// (parsed methods, rig cameras, the dataset).
#[derive(Debug)]
pub(super) struct Sweep<'a> {
    spec: &'a ExperimentSpec,
    kind: KindSweep<'a>,
}

#[derive(Debug)]
enum KindSweep<'a> {
    Sensitivity(&'a SensitivitySpec, SensitivitySweep<'a>),
    Synthetic(&'a ReconstructionSpec, ReconstructionSweep<'a>),
    /// Boxed: it holds the dataset when re-referenced.
    Real(&'a RealReconstructionSpec, Box<RealReconstructionSweep<'a>>),
}

impl<'a> Sweep<'a> {
    /// Prepares `spec`, which must be validated and have its defaults filled in, a real
    /// dataset from `datasets`.
    ///
    /// # Errors
    /// Those of building a custom rig's cameras or of loading or re-referencing a dataset.
    pub(super) fn new(
        spec: &'a ExperimentSpec,
        datasets: &dyn DatasetSource,
    ) -> Result<Self, ExperimentError> {
        let kind = match spec {
            ExperimentSpec::Sensitivity(s) => KindSweep::Sensitivity(s, SensitivitySweep::new(s)?),
            ExperimentSpec::SyntheticReconstruction(s) => {
                KindSweep::Synthetic(s, ReconstructionSweep::new(s)?)
            }
            ExperimentSpec::RealReconstruction(s) => {
                KindSweep::Real(s, Box::new(RealReconstructionSweep::new(s, datasets)?))
            }
        };
        Ok(Self { spec, kind })
    }

    pub(super) fn spec(&self) -> &ExperimentSpec {
        self.spec
    }

    /// Number of methods, the length of every unit's outcome.
    pub(super) fn methods(&self) -> usize {
        match self.kind {
            KindSweep::Sensitivity(s, _) => s.methods.len(),
            KindSweep::Synthetic(s, _) => s.methods.len(),
            KindSweep::Real(s, _) => s.methods.len(),
        }
    }

    /// An empty outcome list of this kind.
    pub(super) fn no_outcomes(&self) -> Outcomes {
        match self.kind {
            KindSweep::Synthetic(..) | KindSweep::Real(..) => Outcomes::Runs(Vec::new()),
            KindSweep::Sensitivity(..) => Outcomes::Values(Vec::new()),
        }
    }

    /// Runs the work units `units` in parallel on rayon's current pool, polling
    /// `progress.is_cancelled()` before each and calling `progress.advance(1)` after each.
    ///
    /// # Errors
    /// [`ExperimentError::Cancelled`] once cancelled; [`ExperimentError::NoVisiblePoint`]
    /// when a custom rig and region share (almost) no visible point.
    pub(super) fn run(
        &self,
        units: Range<usize>,
        progress: &dyn Progress,
    ) -> Result<Outcomes, ExperimentError> {
        Ok(match &self.kind {
            KindSweep::Sensitivity(_, s) => Outcomes::Values(each(units, progress, |u| s.unit(u))?),
            KindSweep::Synthetic(_, s) => Outcomes::Runs(each(units, progress, |u| s.unit(u))?),
            KindSweep::Real(_, s) => Outcomes::Runs(each(units, progress, |u| Ok(s.unit(u)))?),
        })
    }

    /// The result of the outcomes of every unit in unit order, each with
    /// [`Self::methods`] entries (checked by the caller).
    ///
    /// # Errors
    /// [`ExperimentError::Assembly`] for outcomes of another kind.
    pub(super) fn result(&self, outcomes: &Outcomes) -> Result<ExperimentResult, ExperimentError> {
        let spec = self.spec;
        let base = |metric: &str, unit: &str, level_label: String| ExperimentResult {
            schema_version: SCHEMA_VERSION,
            trilab_version: env!("CARGO_PKG_VERSION").to_owned(),
            kind: spec.kind().to_owned(),
            seed: spec.seed(),
            metric: metric.to_owned(),
            unit: unit.to_owned(),
            level_label,
            configurations: Vec::new(),
            methods: Vec::new(),
            series: Vec::new(),
            poses: Vec::new(),
            spec: spec.clone(),
        };
        Ok(match (&self.kind, outcomes) {
            (KindSweep::Sensitivity(s, sweep), Outcomes::Values(values)) => {
                let n = s.noise;
                ExperimentResult {
                    configurations: s.configurations.iter().map(|r| r.name()).collect(),
                    methods: s.methods.clone(),
                    series: sweep.series(values),
                    ..base(
                        s.metric.id(),
                        s.metric.unit(),
                        format!(
                            "noise level L (sigma_c = {} L, sigma_r = {} L deg, sigma_px = {} L px)",
                            n.position_sigma, n.rotation_sigma_deg, n.pixel_sigma_px
                        ),
                    )
                }
            }
            (KindSweep::Synthetic(s, sweep), Outcomes::Runs(runs)) => ExperimentResult {
                configurations: vec![s.rig.name()],
                methods: series_methods(&s.methods, &s.options),
                series: sweep.series(runs),
                poses: sweep.poses(runs),
                ..base(
                    "reconstruction",
                    "world units",
                    "pixel noise sigma (px)".to_owned(),
                )
            },
            (KindSweep::Real(s, sweep), Outcomes::Runs(runs)) => {
                let series = sweep.series(runs);
                let mut configurations: Vec<String> =
                    series.iter().map(|x| x.configuration.clone()).collect();
                configurations.dedup();
                ExperimentResult {
                    configurations,
                    methods: series_methods(&s.methods, &s.options),
                    series,
                    poses: sweep.poses(runs),
                    ..base(
                        "position",
                        "dataset units (metres)",
                        format!(
                            "subset of {} views (0 = every run of every subset)",
                            s.views_per_subset
                        ),
                    )
                }
            }
            (_, other) => {
                return Err(ExperimentError::Assembly(format!(
                    "{} outcomes do not fit a {} spec",
                    other.name(),
                    spec.kind()
                )));
            }
        })
    }
}

/// The series' method ids of a reconstruction: the spec's methods, then with bundle
/// adjustment each method's id after it ([`adjusted_id`]).
fn series_methods(methods: &[String], options: &ReconstructionOptions) -> Vec<String> {
    let mut ids = methods.to_vec();
    if options.bundle_adjustment.is_some() {
        ids.extend(methods.iter().map(|m| adjusted_id(m)));
    }
    ids
}

/// `unit` over `units` in parallel with progress and cancellation, in unit order.
fn each<T: Send>(
    units: Range<usize>,
    progress: &dyn Progress,
    unit: impl Fn(usize) -> Result<T, ExperimentError> + Sync,
) -> Result<Vec<T>, ExperimentError> {
    units
        .into_par_iter()
        .map(|u| {
            if progress.is_cancelled() {
                return Err(ExperimentError::Cancelled);
            }
            let outcome = unit(u);
            progress.advance(1);
            outcome
        })
        .collect()
}
