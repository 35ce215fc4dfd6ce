//! Calibrated reconstruction as a job: the body of `POST /v1/reconstructions` in, the
//! [`ReconstructionResultDto`] document out, with figures of the point errors when ground-
//! truth points were given.

use std::ops::ControlFlow;

use crate::api::config::Limits;
use crate::api::dto::reconstruction::ReconstructionRequest;
use crate::api::dto::reconstruction_result::ReconstructionResultDto;
use crate::api::error::ApiError;
use crate::experiments::figures::reconstruction_figures;
use crate::jobs::{Document, Figure, JobFailure, JobKind, JobOutput, JobProgress};
use crate::sfm::{SfmError, Step, reconstruct_observed};

/// The `reconstruction` job kind.
#[derive(Debug, Clone, Copy)]
pub struct ReconstructionJob {
    pub limits: Limits,
}

impl ReconstructionJob {
    pub const NAME: &'static str = "reconstruction";

    /// Everything `run` checks, done at submission so errors are 422s with pointers.
    pub fn validate(&self, request: &ReconstructionRequest) -> Result<(), ApiError> {
        request.to_input(&self.limits).map(|_| ())
    }
}

impl JobKind for ReconstructionJob {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    /// One unit of progress per step of the pipeline ([`Step`]: each camera pair, the
    /// viewing graph, each method's triangulation, evaluation and bundle adjustment); a
    /// cancellation stops it at the next step. Stages: `estimating pairs`, `averaging the
    /// viewing graph`, then per method `triangulating`, `evaluating` (with ground-truth
    /// points) and `adjusting` (with `options.bundle_adjustment`).
    fn run(&self, input: &Document, progress: &dyn JobProgress) -> Result<JobOutput, JobFailure> {
        let request: ReconstructionRequest = input
            .parse_json()
            .map_err(|e| JobFailure::Failed(format!("stored input does not parse: {e}")))?;
        let (input, options) = request
            .to_input(&self.limits)
            .map_err(|e| JobFailure::Failed(e.to_string()))?;
        progress.set_total(Step::count(&input, &options) as u64);
        progress.set_stage("estimating pairs");
        if progress.is_cancelled() {
            return Err(JobFailure::Cancelled);
        }
        let evaluated = input
            .ground_truth
            .as_ref()
            .is_some_and(|g| g.points.is_some());
        let adjusted = options.bundle_adjustment.is_some();
        let n = input.intrinsics.len();
        let pairs = n * n.saturating_sub(1) / 2;
        let mut pairs_done = 0;
        // Each step is reported once done: the stage becomes the next step's.
        let mut observe = |step: Step| {
            match step {
                Step::Pair { .. } => {
                    pairs_done += 1;
                    if pairs_done == pairs {
                        progress.set_stage("averaging the viewing graph");
                    }
                }
                Step::Triangulation(_) if evaluated => progress.set_stage("evaluating"),
                Step::Triangulation(_) | Step::Evaluation(_) if adjusted => {
                    progress.set_stage("adjusting")
                }
                Step::ViewingGraph
                | Step::Triangulation(_)
                | Step::Evaluation(_)
                | Step::Adjustment(_) => progress.set_stage("triangulating"),
            }
            progress.advance(1);
            if progress.is_cancelled() {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            }
        };
        let reconstruction =
            reconstruct_observed(&input, &options, &mut observe).map_err(|e| match e {
                SfmError::Stopped => JobFailure::Cancelled,
                e => JobFailure::Failed(e.to_string()),
            })?;
        let figures = reconstruction_figures(&reconstruction.methods)
            .into_iter()
            .map(|f| Figure {
                name: f.name,
                svg: f.svg,
            })
            .collect();
        let result = serde_json::to_value(ReconstructionResultDto::new(reconstruction, &request))
            .map(|value| Document::from_json(&value))
            .map_err(|e| JobFailure::Failed(e.to_string()))?;
        Ok(JobOutput { result, figures })
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Mutex;

    use nalgebra::Vector3;
    use serde_json::{Value, json};

    use super::*;
    use crate::geometry::{Camera, Intrinsics};

    /// Counts what the job reports; cancelled once `cancel_after` units are done.
    #[derive(Default)]
    struct Recorder {
        totals: Mutex<Vec<u64>>,
        done: Mutex<u64>,
        stages: Mutex<Vec<String>>,
        cancel_after: Option<u64>,
    }

    impl JobProgress for Recorder {
        fn set_total(&self, total: u64) {
            self.totals.lock().unwrap().push(total);
        }

        fn set_stage(&self, stage: &'static str) {
            self.stages.lock().unwrap().push(stage.to_owned());
        }

        fn advance(&self, units: u64) {
            *self.done.lock().unwrap() += units;
        }

        fn is_cancelled(&self) -> bool {
            self.cancel_after
                .is_some_and(|after| *self.done.lock().unwrap() >= after)
        }
    }

    /// Three cameras looking at 30 exactly observed points, with the points as ground truth.
    fn request() -> Value {
        let k = Intrinsics::new(500.0, 500.0, 320.0, 240.0);
        let cameras: Vec<Camera> = [[-3.0, 0.0, -10.0], [0.0, 2.0, -10.0], [3.0, 0.5, -9.0]]
            .into_iter()
            .map(|c| Camera::look_at(k, Vector3::from(c), Vector3::zeros(), -Vector3::y()))
            .collect::<Result<_, _>>()
            .unwrap();
        let points: Vec<Vector3<f64>> = (0..30)
            .map(|i| {
                let t = f64::from(i);
                Vector3::new(
                    (t * 0.37) % 2.0 - 1.0,
                    (t * 0.53) % 2.0 - 1.0,
                    (t * 0.71) % 2.0 - 1.0,
                )
            })
            .collect();
        let tracks: Vec<Value> = points
            .iter()
            .map(|p| {
                let observations: Vec<Value> = cameras
                    .iter()
                    .enumerate()
                    .map(|(i, c)| {
                        let pixel = c.project(p).unwrap();
                        json!({"camera": i, "pixel": [pixel.x, pixel.y]})
                    })
                    .collect();
                json!({"observations": observations})
            })
            .collect();
        let intrinsics = json!({"fx": 500.0, "fy": 500.0, "cx": 320.0, "cy": 240.0});
        json!({
            "cameras": [{"intrinsics": intrinsics}, {"intrinsics": intrinsics}, {"intrinsics": intrinsics}],
            "tracks": tracks,
            "methods": ["midpoint", "l2"],
            "ground_truth": {"points": points.iter().map(|p| [p.x, p.y, p.z]).collect::<Vec<_>>()},
        })
    }

    fn job() -> ReconstructionJob {
        ReconstructionJob {
            limits: Limits::default(),
        }
    }

    /// `request` as a stored input.
    fn input(request: &Value) -> Document {
        Document::from_json(request)
    }

    #[test]
    fn progress_counts_pairs_graph_triangulations_and_evaluations() {
        let recorder = Recorder::default();
        let output = job().run(&input(&request()), &recorder).unwrap();
        // 3 pairs, the viewing graph, 2 methods triangulated and evaluated.
        assert_eq!(*recorder.totals.lock().unwrap(), [8]);
        assert_eq!(*recorder.done.lock().unwrap(), 8);
        let names: Vec<&str> = output.figures.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["point_errors", "point_error_quantiles"]);
    }

    #[test]
    fn bundle_adjustment_adds_an_adjusting_stage_and_a_step_per_method() {
        let mut request = request();
        request["options"] = json!({"bundle_adjustment": {}});
        let recorder = Recorder::default();
        let output = job().run(&input(&request), &recorder).unwrap();
        // 3 pairs, the viewing graph, 2 methods triangulated, evaluated and adjusted.
        assert_eq!(*recorder.totals.lock().unwrap(), [10]);
        assert_eq!(*recorder.done.lock().unwrap(), 10);
        let stages = recorder.stages.lock().unwrap().clone();
        assert_eq!(
            stages,
            [
                "estimating pairs",
                "averaging the viewing graph",
                "triangulating",
                "evaluating",
                "adjusting",
                "triangulating",
                "evaluating",
                "adjusting",
                "triangulating",
            ]
        );
        let result: Value = output.result.parse_json().unwrap();
        for method in result["results"].as_array().unwrap() {
            let report = &method["adjustment"]["bundle_adjustment"];
            assert!(
                report["final_cost"].as_f64().unwrap() <= report["initial_cost"].as_f64().unwrap()
            );
        }
    }

    #[test]
    fn without_ground_truth_there_is_no_evaluation_and_no_figure() {
        let mut request = request();
        request.as_object_mut().unwrap().remove("ground_truth");
        let recorder = Recorder::default();
        let output = job().run(&input(&request), &recorder).unwrap();
        // 3 pairs, the viewing graph, 2 methods triangulated.
        assert_eq!(*recorder.totals.lock().unwrap(), [6]);
        assert_eq!(*recorder.done.lock().unwrap(), 6);
        assert!(output.figures.is_empty());
    }

    #[test]
    fn a_cancellation_stops_the_pipeline_at_the_next_step() {
        for after in [0, 2, 5] {
            let recorder = Recorder {
                cancel_after: Some(after),
                ..Recorder::default()
            };
            let outcome = job().run(&input(&request()), &recorder);
            assert!(matches!(outcome, Err(JobFailure::Cancelled)), "{after}");
            assert_eq!(*recorder.done.lock().unwrap(), after);
        }
    }
}
