//! How often N-view L2's single-start local minimum is not the least-cost one: every
//! point of every run of a three-or-more-view reconstruction, triangulated by [`L2`] and
//! by [`l2_multistart`] on the run's estimated cameras.
//!
//! [`L2`]: crate::triangulation::L2

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::real_reconstruction::RealReconstructionSweep;
use super::reconstruction::ReconstructionSweep;
use super::{ExperimentError, ExperimentSpec, SpecError};
use crate::datasets::BundledDatasets;
use crate::geometry::Camera;
use crate::sfm::{Reconstruction, ReconstructionOptions};
use crate::triangulation::{Method, Track, TriangulationOptions, View, l2_multistart};

/// A cost lower by more than this fraction is a different, better minimum (two starts
/// reaching the same minimum agree to about 1e-14).
pub const BEATEN_RELATIVE_DECREASE: f64 = 1e-9;

/// A beaten point whose local minimum is this many times farther from camera 0 (the
/// estimate's origin) than the multi-start one ran off towards infinity.
pub const FAR_FACTOR: f64 = 1000.0;

/// The multi-start measurement of one spec.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct L2Optimality {
    pub seed: u64,
    /// Runs whose pipeline gave cameras.
    pub runs: usize,
    /// Points triangulated by both.
    pub points: usize,
    /// Points whose multi-start cost is lower by more than [`BEATEN_RELATIVE_DECREASE`].
    pub beaten: usize,
    /// The largest relative cost decrease `(local - best) / local` over the points.
    pub largest_relative_decrease: f64,
    /// Beaten points whose local minimum ran off towards infinity ([`FAR_FACTOR`]).
    pub ran_off: usize,
    /// Among the other beaten points, the largest distance between the two, relative to
    /// the multi-start point's distance from camera 0.
    pub largest_relative_move: f64,
    /// Starts per point, the local one included (1 + the view pairs).
    pub starts: usize,
}

/// Measures the spec's reconstructions (synthetic or real, three or more views).
///
/// # Errors
/// An invalid spec, a sensitivity spec or one with two views.
pub fn l2_optimality(spec: &ExperimentSpec) -> Result<L2Optimality, ExperimentError> {
    spec.validate()?;
    let spec = spec.with_defaults();
    let methods = vec![Method::L2.id().to_owned()];
    let per_run: Vec<Option<Tally>> = match &spec {
        ExperimentSpec::SyntheticReconstruction(s) => {
            let s = super::ReconstructionSpec {
                methods,
                ..s.clone()
            };
            three_views(s.rig.cameras()?.len())?;
            let sweep = ReconstructionSweep::new(&s)?;
            (0..s.trials)
                .into_par_iter()
                .map(|run| {
                    let (input, options, reconstruction) = sweep.reconstruction(run).ok()?;
                    tally(&input.tracks, &reconstruction.ok()?, &options)
                })
                .collect()
        }
        ExperimentSpec::RealReconstruction(s) => {
            three_views(s.views_per_subset)?;
            let s = super::RealReconstructionSpec {
                methods,
                ..s.clone()
            };
            let sweep = RealReconstructionSweep::new(&s, &BundledDatasets)?;
            (0..s.work() as usize)
                .into_par_iter()
                .map(|unit| {
                    let (input, reconstruction) = sweep.reconstruction(unit).ok()?;
                    tally(&input.tracks, &reconstruction.ok()?, &s.options)
                })
                .collect()
        }
        ExperimentSpec::Sensitivity(_) => {
            return Err(SpecError::new("/kind", "the measurement needs a reconstruction").into());
        }
    };
    let runs: Vec<Tally> = per_run.into_iter().flatten().collect();
    Ok(L2Optimality {
        seed: spec.seed(),
        runs: runs.len(),
        points: runs.iter().map(|t| t.points).sum(),
        beaten: runs.iter().map(|t| t.beaten).sum(),
        largest_relative_decrease: runs.iter().map(|t| t.decrease).fold(0.0, f64::max),
        ran_off: runs.iter().map(|t| t.ran_off).sum(),
        largest_relative_move: runs.iter().map(|t| t.moved).fold(0.0, f64::max),
        starts: runs.iter().map(|t| t.starts).max().unwrap_or_default(),
    })
}

fn three_views(views: usize) -> Result<(), ExperimentError> {
    if views < 3 {
        return Err(SpecError::new(
            "/views",
            format!("L2 is exact for two views; the measurement needs three or more, got {views}"),
        )
        .into());
    }
    Ok(())
}

#[derive(Debug, Default)]
struct Tally {
    points: usize,
    beaten: usize,
    decrease: f64,
    ran_off: usize,
    moved: f64,
    starts: usize,
}

/// The multi-start outcome of every track of one run on its estimated cameras.
fn tally(
    tracks: &[Track],
    reconstruction: &Reconstruction,
    options: &ReconstructionOptions,
) -> Option<Tally> {
    let cameras: Vec<Camera> = reconstruction
        .cameras
        .iter()
        .map(|c| c.camera().ok())
        .collect::<Option<_>>()?;
    let triangulation: &TriangulationOptions = &options.triangulation;
    let mut t = Tally::default();
    for track in tracks {
        let views: Vec<View<'_>> = track
            .observations
            .iter()
            .map(|o| View::new(&cameras[o.camera], o.pixel))
            .collect();
        let Ok(outcome) = l2_multistart(&views, triangulation) else {
            continue;
        };
        t.points += 1;
        t.starts = t.starts.max(outcome.starts);
        let decrease = (outcome.local_cost - outcome.best_cost) / outcome.local_cost;
        if decrease.is_finite() && decrease > BEATEN_RELATIVE_DECREASE {
            t.beaten += 1;
            t.decrease = t.decrease.max(decrease);
            let (local, best) = (outcome.local.norm(), outcome.best.norm());
            if local > FAR_FACTOR * best {
                t.ran_off += 1;
            } else {
                t.moved = t.moved.max((outcome.local - outcome.best).norm() / best);
            }
        }
    }
    Some(t)
}
