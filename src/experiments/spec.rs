//! Experiment specs: what to sweep, with documented defaults and validation whose errors
//! point at the offending field.

use serde::{Deserialize, Serialize};

use super::spec_checks::{default_methods, validate_adjustment, validate_methods, validate_trials};
use super::{NoiseSpec, RealReconstructionSpec, Region, Rig, SpecError};
use crate::datasets::{BundledDatasets, DatasetSource};
use crate::sfm::ReconstructionOptions;

/// Most noise levels of one sensitivity spec.
pub const MAX_LEVELS: usize = 1000;
/// Most configurations (rigs) of one sensitivity spec.
pub const MAX_CONFIGURATIONS: usize = 64;

/// An experiment, tagged by `kind`. New kinds are added as new variants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ExperimentSpec {
    /// Sensitivity of the triangulation error to camera-pose (and pixel) noise, figs 3-5.
    Sensitivity(SensitivitySpec),
    /// Full synthetic reconstruction (poses estimated from noisy pixels), figs 6-11.
    SyntheticReconstruction(ReconstructionSpec),
    /// Full reconstruction from random correspondences of a real dataset, figs 12-14.
    RealReconstruction(RealReconstructionSpec),
}

/// Which error a sensitivity experiment measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// `|p^ - p|` for one point, world units (paper eq. err_t).
    #[default]
    Position,
    /// `| |p1 - p2| - |p1^ - p2^| |` for two points, world units (eq. err_d).
    Distance,
    /// `| angle(p2^ - p1^, p3^ - p1^) - angle(p2 - p1, p3 - p1) |` for three points,
    /// degrees (eq. err_a).
    Angle,
}

impl Metric {
    /// Points drawn per trial.
    pub fn points(self) -> usize {
        match self {
            Metric::Position => 1,
            Metric::Distance => 2,
            Metric::Angle => 3,
        }
    }

    /// Unit of the error.
    pub fn unit(self) -> &'static str {
        match self {
            Metric::Position | Metric::Distance => "world units",
            Metric::Angle => "degrees",
        }
    }

    pub fn id(self) -> &'static str {
        match self {
            Metric::Position => "position",
            Metric::Distance => "distance",
            Metric::Angle => "angle",
        }
    }
}

/// A sensitivity sweep: per configuration and noise level, `trials` random scenes whose
/// cameras are perturbed, triangulated by every method from exact (or noisy) pixels.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SensitivitySpec {
    /// Default `position`.
    pub metric: Metric,
    /// The camera rigs, one panel each. Default `["conf1", "conf2", "conf3"]`.
    pub configurations: Vec<Rig>,
    /// Where the points are drawn. Default: the ball of radius 0.25 at the origin.
    pub points: Region,
    /// Noise levels `L` (the x axis). Default 1, 2, ..., 10.
    pub levels: Vec<f64>,
    /// Standard deviations at level 1 (multiplied by `L`). Default 0.01 world units,
    /// 0.1 degrees, 0 pixels.
    pub noise: NoiseSpec,
    /// The level-1 noise the `uncertainty` method is told it faces (it is multiplied by
    /// `L` too). Default (absent): the true `noise`. Set it to study a mis-specified
    /// model; the other methods ignore it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub uncertainty_noise: Option<NoiseSpec>,
    /// Trials per configuration and level. Default 100.
    pub trials: usize,
    /// Method ids. Default (empty): every method that takes the rigs' view counts.
    pub methods: Vec<String>,
    /// The method the figures compare every other method with (one of `methods`).
    /// Default (absent): `midpoint`, or the first method when midpoint is not run.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reference_method: Option<String>,
    /// Seed of the random streams. Default 1.
    pub seed: u64,
}

impl Default for SensitivitySpec {
    fn default() -> Self {
        Self {
            metric: Metric::Position,
            configurations: vec![Rig::Conf1, Rig::Conf2, Rig::Conf3],
            points: Region::PAPER_BALL,
            levels: (1..=10).map(f64::from).collect(),
            noise: NoiseSpec::PAPER,
            uncertainty_noise: None,
            trials: 100,
            methods: Vec::new(),
            reference_method: None,
            seed: 1,
        }
    }
}

/// Full reconstruction runs: per run, random points seen by every camera, noisy pixels,
/// camera poses estimated from them (essential matrices, viewing graph), points
/// triangulated by every method and aligned onto the truth (similarity, Umeyama).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct ReconstructionSpec {
    /// The cameras. Default `two_camera` (fig 6); `three_camera` for fig 9.
    pub rig: Rig,
    /// Where the points are drawn. Default: the box 3 x 8 x 6 centred at the origin.
    pub points: Region,
    /// Points per run. Default 20.
    pub num_points: usize,
    /// Pixel noise per image coordinate, pixels. Default 1.
    pub pixel_sigma_px: f64,
    /// Runs. Default 100.
    pub trials: usize,
    /// Runs drawn in the per-run figure (figs 7 and 10). Default 10.
    pub runs_shown: usize,
    /// Method ids. Default (empty): every method that takes the rig's view count.
    pub methods: Vec<String>,
    /// Seed of the random streams. Default 1.
    pub seed: u64,
    /// Pipeline settings (solver, RANSAC, rotation averaging, triangulation options);
    /// default: five-point on all points, no RANSAC, chordal rotation averaging. Its
    /// `seed` is replaced per run by a draw from the run's stream.
    #[cfg_attr(feature = "service", schema(value_type = Object))]
    pub options: ReconstructionOptions,
    /// The pose noise the `uncertainty` method is told (it is told `pixel_sigma_px` too).
    /// Default `exact`; `calibrated`: the pipeline's pose noise measured on a pilot.
    pub uncertainty_pose: UncertaintyPose,
}

impl Default for ReconstructionSpec {
    fn default() -> Self {
        Self {
            rig: Rig::TwoCamera,
            points: Region::PAPER_BOX,
            num_points: 20,
            pixel_sigma_px: 1.0,
            trials: 100,
            runs_shown: 10,
            methods: Vec::new(),
            seed: 1,
            options: ReconstructionOptions::default(),
            uncertainty_pose: UncertaintyPose::Exact,
        }
    }
}

/// How the `uncertainty` method of a synthetic reconstruction is told the pose noise of
/// the estimated cameras (it is always told the spec's pixel noise).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case")]
pub enum UncertaintyPose {
    /// The poses are treated as exact: the pipeline reports no pose covariance. The method
    /// is then first-order L2 reprojection.
    #[default]
    Exact,
    /// Per camera, isotropic sigmas equal to the root mean square per axis of that
    /// camera's pose error (rotation vector and centre, in the estimate's gauge: camera 0
    /// at `[I | 0]`, the scale fitted to the true centres) over a pilot of `trials`
    /// reconstructions drawn on a separate random stream: the pipeline's pose noise level,
    /// known to the method as the sensitivity sweeps' noise is. Not the runs' own errors.
    Calibrated,
}

/// Most points per reconstruction run.
pub const MAX_POINTS: usize = 100_000;

impl ReconstructionSpec {
    pub fn validate(&self) -> Result<(), SpecError> {
        let cameras = self.rig.cameras().map_err(|e| e.under("/rig"))?;
        self.points.validate().map_err(|e| e.under("/points"))?;
        let centre = self.points.center();
        if let Some(j) = cameras.iter().position(|c| c.observe(&centre).is_none()) {
            return Err(SpecError::new(
                "/rig",
                format!("camera {j} does not see the centre of the point region"),
            ));
        }
        let needed = self.options.estimation.solver.sample_size().max(3);
        if self.num_points < needed || self.num_points > MAX_POINTS {
            return Err(SpecError::new(
                "/num_points",
                format!(
                    "must be between {needed} (the {} solver's minimum) and {MAX_POINTS}, got {}",
                    self.options.estimation.solver.name(),
                    self.num_points
                ),
            ));
        }
        if !(self.pixel_sigma_px.is_finite() && self.pixel_sigma_px >= 0.0) {
            return Err(SpecError::new(
                "/pixel_sigma_px",
                format!("must be a finite number >= 0, got {}", self.pixel_sigma_px),
            ));
        }
        validate_trials("/trials", self.trials)?;
        if self.runs_shown > self.trials {
            return Err(SpecError::new(
                "/runs_shown",
                format!(
                    "must be at most trials ({}), got {}",
                    self.trials, self.runs_shown
                ),
            ));
        }
        self.options
            .estimation
            .validate()
            .map_err(|e| SpecError::new("/options/estimation", e.to_string()))?;
        validate_adjustment(&self.options)?;
        validate_methods(&self.methods, &[self.rig.len()])
    }
}

/// Replacements for some fields of a spec (e.g. a preset run with fewer trials).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "service", derive(utoipa::ToSchema))]
#[serde(default, deny_unknown_fields)]
pub struct SpecOverrides {
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    /// Sensitivity specs only.
    pub levels: Option<Vec<f64>>,
    pub methods: Option<Vec<String>>,
}

impl ExperimentSpec {
    /// The `kind` tag.
    pub fn kind(&self) -> &'static str {
        match self {
            ExperimentSpec::Sensitivity(_) => "sensitivity",
            ExperimentSpec::SyntheticReconstruction(_) => "synthetic_reconstruction",
            ExperimentSpec::RealReconstruction(_) => "real_reconstruction",
        }
    }

    /// Checks every field; the error's pointer is relative to the spec object. A
    /// `real_reconstruction` spec must name a bundled dataset.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_with(&BundledDatasets)
    }

    /// [`Self::validate`] with the datasets of `datasets`.
    pub fn validate_with(&self, datasets: &dyn DatasetSource) -> Result<(), SpecError> {
        match self {
            ExperimentSpec::Sensitivity(spec) => spec.validate(),
            ExperimentSpec::SyntheticReconstruction(spec) => spec.validate(),
            ExperimentSpec::RealReconstruction(spec) => spec.validate_with(datasets),
        }
    }

    /// The spec with its defaults made explicit (the method list filled in).
    pub fn with_defaults(&self) -> ExperimentSpec {
        self.with_defaults_with(&BundledDatasets)
    }

    /// [`Self::with_defaults`] with the datasets of `datasets` (a real dataset's subsets).
    pub fn with_defaults_with(&self, datasets: &dyn DatasetSource) -> ExperimentSpec {
        match self {
            ExperimentSpec::Sensitivity(spec) => {
                let mut spec = spec.clone();
                if spec.methods.is_empty() {
                    spec.methods = default_methods(&spec.view_counts());
                }
                spec.uncertainty_noise.get_or_insert(spec.noise);
                ExperimentSpec::Sensitivity(spec)
            }
            ExperimentSpec::SyntheticReconstruction(spec) => {
                let mut spec = spec.clone();
                if spec.methods.is_empty() {
                    spec.methods = default_methods(&[spec.rig.len()]);
                }
                ExperimentSpec::SyntheticReconstruction(spec)
            }
            ExperimentSpec::RealReconstruction(spec) => {
                ExperimentSpec::RealReconstruction(spec.with_defaults_with(datasets))
            }
        }
    }

    pub fn seed(&self) -> u64 {
        match self {
            ExperimentSpec::Sensitivity(spec) => spec.seed,
            ExperimentSpec::SyntheticReconstruction(spec) => spec.seed,
            ExperimentSpec::RealReconstruction(spec) => spec.seed,
        }
    }

    /// Units of work `run` reports to its progress (trials or runs).
    pub fn work(&self) -> u64 {
        match self {
            ExperimentSpec::Sensitivity(spec) => {
                (spec.configurations.len() * spec.levels.len() * spec.trials) as u64
            }
            ExperimentSpec::SyntheticReconstruction(spec) => spec.trials as u64,
            ExperimentSpec::RealReconstruction(spec) => spec.work(),
        }
    }

    /// The spec with `overrides` applied, validated.
    ///
    /// # Errors
    /// An override this kind has no field for, or a spec that no longer validates.
    pub fn with_overrides(&self, overrides: &SpecOverrides) -> Result<ExperimentSpec, SpecError> {
        self.with_overrides_with(overrides, &BundledDatasets)
    }

    /// [`Self::with_overrides`], validated with the datasets of `datasets`.
    ///
    /// # Errors
    /// As [`Self::with_overrides`].
    pub fn with_overrides_with(
        &self,
        overrides: &SpecOverrides,
        datasets: &dyn DatasetSource,
    ) -> Result<ExperimentSpec, SpecError> {
        let mut spec = self.clone();
        match &mut spec {
            ExperimentSpec::Sensitivity(s) => {
                if let Some(trials) = overrides.trials {
                    s.trials = trials;
                }
                if let Some(seed) = overrides.seed {
                    s.seed = seed;
                }
                if let Some(levels) = &overrides.levels {
                    s.levels = levels.clone();
                }
                if let Some(methods) = &overrides.methods {
                    s.methods = methods.clone();
                }
            }
            ExperimentSpec::SyntheticReconstruction(s) => {
                if let Some(trials) = overrides.trials {
                    s.trials = trials;
                    s.runs_shown = s.runs_shown.min(trials);
                }
                if let Some(seed) = overrides.seed {
                    s.seed = seed;
                }
                if overrides.levels.is_some() {
                    return Err(SpecError::new(
                        "/levels",
                        "synthetic_reconstruction has no noise levels (set pixel_sigma_px)",
                    ));
                }
                if let Some(methods) = &overrides.methods {
                    s.methods = methods.clone();
                }
            }
            ExperimentSpec::RealReconstruction(s) => {
                if let Some(runs) = overrides.trials {
                    s.runs = runs;
                }
                if let Some(seed) = overrides.seed {
                    s.seed = seed;
                }
                if overrides.levels.is_some() {
                    return Err(SpecError::new(
                        "/levels",
                        "a real_reconstruction spec has no noise levels",
                    ));
                }
                if let Some(methods) = &overrides.methods {
                    s.methods = methods.clone();
                }
            }
        }
        spec.validate_with(datasets)?;
        Ok(spec)
    }
}

impl SensitivitySpec {
    /// Camera count of each configuration.
    pub fn view_counts(&self) -> Vec<usize> {
        self.configurations.iter().map(Rig::len).collect()
    }

    pub fn validate(&self) -> Result<(), SpecError> {
        if self.configurations.is_empty() || self.configurations.len() > MAX_CONFIGURATIONS {
            return Err(SpecError::new(
                "/configurations",
                format!(
                    "needs 1 to {MAX_CONFIGURATIONS} configurations, got {}",
                    self.configurations.len()
                ),
            ));
        }
        self.points.validate().map_err(|e| e.under("/points"))?;
        for (i, rig) in self.configurations.iter().enumerate() {
            let pointer = format!("/configurations/{i}");
            let cameras = rig.cameras().map_err(|e| e.under(&pointer))?;
            let centre = self.points.center();
            if let Some(j) = cameras.iter().position(|c| c.observe(&centre).is_none()) {
                return Err(SpecError::new(
                    pointer,
                    format!("camera {j} does not see the centre of the point region"),
                ));
            }
        }
        validate_levels(&self.levels)?;
        self.noise.validate().map_err(|e| e.under("/noise"))?;
        if let Some(told) = &self.uncertainty_noise {
            told.validate().map_err(|e| e.under("/uncertainty_noise"))?;
        }
        validate_trials("/trials", self.trials)?;
        validate_methods(&self.methods, &self.view_counts())?;
        self.validate_reference()
    }

    /// The reference method, when named, must be one of the methods run.
    fn validate_reference(&self) -> Result<(), SpecError> {
        let Some(reference) = &self.reference_method else {
            return Ok(());
        };
        let run = if self.methods.is_empty() {
            default_methods(&self.view_counts())
        } else {
            self.methods.clone()
        };
        if run.contains(reference) {
            return Ok(());
        }
        let reason = match reference.parse::<crate::triangulation::Method>() {
            Err(e) => e.to_string(),
            Ok(_) => format!(
                "method {reference} is not one of the methods run ({})",
                run.join(", ")
            ),
        };
        Err(SpecError::new("/reference_method", reason))
    }
}

fn validate_levels(levels: &[f64]) -> Result<(), SpecError> {
    if levels.is_empty() || levels.len() > MAX_LEVELS {
        return Err(SpecError::new(
            "/levels",
            format!("needs 1 to {MAX_LEVELS} levels, got {}", levels.len()),
        ));
    }
    if let Some(i) = levels.iter().position(|l| !(l.is_finite() && *l >= 0.0)) {
        return Err(SpecError::new(
            format!("/levels/{i}"),
            format!("must be a finite number >= 0, got {}", levels[i]),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::{CameraSpec, CustomRig};
    use crate::triangulation::Method;

    fn sensitivity(json: &str) -> ExperimentSpec {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn defaults_are_the_paper_protocol() {
        let ExperimentSpec::Sensitivity(spec) = sensitivity(r#"{"kind": "sensitivity"}"#) else {
            panic!("not a sensitivity spec")
        };
        assert_eq!(spec, SensitivitySpec::default());
        assert_eq!(spec.levels, (1..=10).map(f64::from).collect::<Vec<_>>());
        assert_eq!((spec.trials, spec.noise), (100, NoiseSpec::PAPER));
        let filled = sensitivity(r#"{"kind": "sensitivity"}"#).with_defaults();
        let ExperimentSpec::Sensitivity(filled) = filled else {
            panic!("not a sensitivity spec")
        };
        assert!(filled.methods.contains(&"midpoint".to_owned()));
    }

    #[test]
    fn unknown_fields_and_kinds_are_rejected() {
        let err = serde_json::from_str::<ExperimentSpec>(r#"{"kind": "sensitivity", "trails": 3}"#)
            .unwrap_err()
            .to_string();
        assert!(err.contains("unknown field `trails`"), "{err}");
        assert!(serde_json::from_str::<ExperimentSpec>(r#"{"kind": "nope"}"#).is_err());
    }

    #[test]
    fn bad_fields_are_reported_with_a_pointer_and_a_reason() {
        let cases = [
            (
                r#"{"kind": "sensitivity", "levels": [1, 2, -3]}"#,
                "/levels/2: must be a finite number >= 0, got -3",
            ),
            (
                r#"{"kind": "sensitivity", "levels": []}"#,
                "/levels: needs 1 to 1000 levels, got 0",
            ),
            (
                r#"{"kind": "sensitivity", "trials": 0}"#,
                "/trials: must be between 1 and 100000, got 0",
            ),
            (
                r#"{"kind": "sensitivity", "noise": {"rotation_sigma_deg": -1}}"#,
                "/noise/rotation_sigma_deg: must be a finite number >= 0, got -1",
            ),
            (
                r#"{"kind": "sensitivity", "points": {"shape": "box", "center": [0, 0, 0], "size": [1, 0, 1]}}"#,
                "/points/size/1: must be a finite number > 0, got 0",
            ),
            (
                r#"{"kind": "sensitivity", "methods": ["midpoint", "midpoint"]}"#,
                "/methods/1: method midpoint is listed twice",
            ),
            (
                r#"{"kind": "sensitivity", "configurations": []}"#,
                "/configurations: needs 1 to 64 configurations, got 0",
            ),
        ];
        for (json, message) in cases {
            assert_eq!(
                sensitivity(json).validate().unwrap_err().to_string(),
                message
            );
        }
        let err = sensitivity(r#"{"kind": "sensitivity", "methods": ["midpoint", "l3"]}"#)
            .validate()
            .unwrap_err();
        assert_eq!(err.pointer, "/methods/1");
        assert!(
            err.reason
                .starts_with("unknown method 'l3' (known: midpoint"),
            "{err}"
        );
    }

    #[test]
    fn a_method_must_take_the_rig_view_count() {
        let two_view: Vec<&Method> = Method::ALL
            .iter()
            .filter(|m| !m.info().views.accepts(3))
            .collect();
        let three = CustomRig {
            name: "three".into(),
            cameras: vec![
                CameraSpec::looking_at([-5.0, -1.0, 0.0], [0.0; 3]),
                CameraSpec::looking_at([-5.0, 1.0, 0.0], [0.0; 3]),
                CameraSpec::looking_at([-5.0, 0.0, 1.0], [0.0; 3]),
            ],
        };
        let spec = SensitivitySpec {
            configurations: vec![Rig::Conf1, Rig::Custom(three)],
            methods: two_view.iter().map(|m| m.id().to_owned()).collect(),
            ..SensitivitySpec::default()
        };
        match two_view.first() {
            Some(method) => assert_eq!(
                spec.validate().unwrap_err().to_string(),
                format!(
                    "/methods/0: method {method} takes exactly 2 views, but a rig has 3 cameras"
                )
            ),
            None => assert_eq!(spec.validate(), Ok(())),
        }
        let defaults = default_methods(&spec.view_counts());
        assert!(
            defaults
                .iter()
                .all(|id| id.parse::<Method>().unwrap().info().views.accepts(3))
        );
    }

    #[test]
    fn a_rig_that_cannot_see_the_points_is_rejected() {
        let away = CustomRig {
            name: "away".into(),
            cameras: vec![
                CameraSpec::looking_at([-5.0, 0.0, 0.0], [-10.0, 0.0, 0.0]),
                CameraSpec::looking_at([-5.0, 1.0, 0.0], [0.0; 3]),
            ],
        };
        let spec = SensitivitySpec {
            configurations: vec![Rig::Custom(away)],
            ..SensitivitySpec::default()
        };
        assert_eq!(
            spec.validate().unwrap_err().to_string(),
            "/configurations/0: camera 0 does not see the centre of the point region"
        );
    }

    #[test]
    fn overrides_replace_fields_and_are_validated() {
        let spec = sensitivity(r#"{"kind": "sensitivity"}"#);
        let overrides = SpecOverrides {
            trials: Some(7),
            levels: Some(vec![0.0, 1.0]),
            ..SpecOverrides::default()
        };
        let ExperimentSpec::Sensitivity(s) = spec.with_overrides(&overrides).unwrap() else {
            panic!("not a sensitivity spec")
        };
        assert_eq!((s.trials, s.levels), (7, vec![0.0, 1.0]));
        let bad = SpecOverrides {
            trials: Some(0),
            ..SpecOverrides::default()
        };
        assert_eq!(spec.with_overrides(&bad).unwrap_err().pointer, "/trials");
    }

    #[test]
    fn reconstruction_specs_default_to_fig_6_and_check_their_fields() {
        let spec: ExperimentSpec =
            serde_json::from_str(r#"{"kind": "synthetic_reconstruction"}"#).unwrap();
        let ExperimentSpec::SyntheticReconstruction(r) = &spec else {
            panic!("not a reconstruction spec")
        };
        assert_eq!(r, &ReconstructionSpec::default());
        assert_eq!((r.num_points, r.trials, r.pixel_sigma_px), (20, 100, 1.0));
        let cases = [
            (
                r#"{"kind": "synthetic_reconstruction", "num_points": 4}"#,
                "/num_points: must be between 5 (the five-point solver's minimum) and 100000, got 4",
            ),
            (
                r#"{"kind": "synthetic_reconstruction", "runs_shown": 20, "trials": 10}"#,
                "/runs_shown: must be at most trials (10), got 20",
            ),
            (
                r#"{"kind": "synthetic_reconstruction", "pixel_sigma_px": -1}"#,
                "/pixel_sigma_px: must be a finite number >= 0, got -1",
            ),
        ];
        for (json, message) in cases {
            let spec: ExperimentSpec = serde_json::from_str(json).unwrap();
            assert_eq!(spec.validate().unwrap_err().to_string(), message);
        }
        let levels = SpecOverrides {
            levels: Some(vec![1.0]),
            ..SpecOverrides::default()
        };
        assert_eq!(spec.with_overrides(&levels).unwrap_err().pointer, "/levels");
    }

    #[test]
    fn a_two_view_method_on_three_cameras_is_named_in_the_error() {
        let two_view = Method::L1;
        let spec = ExperimentSpec::SyntheticReconstruction(ReconstructionSpec {
            rig: Rig::ThreeCamera,
            methods: vec!["midpoint".into(), two_view.id().into()],
            ..ReconstructionSpec::default()
        });
        assert_eq!(
            spec.validate().unwrap_err().to_string(),
            format!("/methods/1: method {two_view} takes exactly 2 views, but a rig has 3 cameras")
        );
    }

    #[test]
    fn the_reference_method_must_be_one_of_the_methods_run() {
        let with = |reference: &str, methods: &[&str]| SensitivitySpec {
            reference_method: Some(reference.to_owned()),
            methods: methods.iter().map(|m| (*m).to_owned()).collect(),
            ..SensitivitySpec::default()
        };
        assert_eq!(with("l2", &[]).validate(), Ok(()));
        assert_eq!(with("l1", &["midpoint", "l1"]).validate(), Ok(()));
        let error = with("l2", &["midpoint", "l1"]).validate().unwrap_err();
        assert_eq!(
            error.to_string(),
            "/reference_method: method l2 is not one of the methods run (midpoint, l1)"
        );
        let error = with("nope", &[]).validate().unwrap_err().to_string();
        assert!(
            error.starts_with("/reference_method: ") && error.contains("nope"),
            "{error}"
        );
        let parsed = sensitivity(r#"{"kind": "sensitivity", "reference_method": "l1"}"#);
        let ExperimentSpec::Sensitivity(parsed) = parsed else {
            panic!("not a sensitivity spec")
        };
        assert_eq!(parsed.reference_method.as_deref(), Some("l1"));
    }
}
