//! `/v1/experiments`: the paper's sweeps (by preset) and custom ones (by spec), as jobs.

use axum::Json;
use axum::extract::State;
use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use super::jobs::submit_checked;
use crate::api::config::Limits;
use crate::api::dto::job_meta::CarriesJobMeta;
use crate::api::error::{ApiError, InvalidKind};
use crate::api::extract::{ApiJson, JsonBody};
use crate::api::kinds::experiment::ExperimentJob;
use crate::api::problems;
use crate::api::state::AppState;
use crate::api::submission_headers::SubmissionHeaders;
use crate::api::usecase::datasets::Datasets;
use crate::datasets::DatasetSource;
use crate::experiments::{ExperimentSpec, Preset, SpecOverrides, preset, presets};

/// A sweep to run: exactly one of `preset` (an id of `GET /v1/experiments/presets`) or
/// `spec`, and optional overrides of the spec's trials, seed, levels and methods.
#[derive(Debug, Clone, Deserialize, Serialize, ToSchema)]
#[serde(deny_unknown_fields)]
#[schema(example = json!({"preset": "fig3-position", "trials": 20, "seed": 7}))]
pub struct ExperimentRequest {
    pub preset: Option<String>,
    pub spec: Option<ExperimentSpec>,
    /// Trials per level (or runs per subset).
    pub trials: Option<usize>,
    pub seed: Option<u64>,
    /// Noise levels (sensitivity sweeps only).
    pub levels: Option<Vec<f64>>,
    /// Method ids.
    pub methods: Option<Vec<String>>,
    /// A name for the job (1 to 200 characters), kept on the job, not in its input.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schema(min_length = 1, max_length = 200)]
    pub name: Option<String>,
    /// Labels of the job (key to value; see docs/api.md), for `GET /v1/jobs?label=`.
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub labels: std::collections::BTreeMap<String, String>,
    /// Where to announce the job's end (a webhook; see docs/api.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub notify: Option<crate::api::dto::job_meta::NotifyDto>,
}

impl JsonBody for ExperimentRequest {}

impl crate::api::dto::job_meta::CarriesJobMeta for ExperimentRequest {
    fn take_meta(&mut self) -> crate::api::dto::job_meta::JobMeta {
        crate::api::dto::job_meta::JobMeta {
            name: self.name.take(),
            labels: std::mem::take(&mut self.labels),
            notify: self.notify.take(),
        }
    }
}

impl ExperimentRequest {
    /// The request of `spec` as it is, without overrides.
    pub fn of_spec(spec: ExperimentSpec) -> Self {
        Self {
            preset: None,
            spec: Some(spec),
            trials: None,
            seed: None,
            levels: None,
            methods: None,
            name: None,
            labels: Default::default(),
            notify: None,
        }
    }

    /// The spec to run, overrides applied and validated (a real dataset from `datasets`);
    /// errors point into the request.
    pub fn resolve(&self, datasets: &dyn DatasetSource) -> Result<ExperimentSpec, ApiError> {
        let spec_error = |e: crate::experiments::SpecError, under: &str| {
            ApiError::invalid(InvalidKind::Spec, format!("{under}{}", e.pointer), e.reason)
        };
        let (spec, base) = match (&self.preset, &self.spec) {
            (Some(id), None) => {
                let preset = preset(id).ok_or_else(|| {
                    ApiError::invalid(
                        InvalidKind::Spec,
                        "/preset",
                        format!("unknown preset '{id}' (see GET /v1/experiments/presets)"),
                    )
                })?;
                (preset.spec, "")
            }
            (None, Some(spec)) => (spec.clone(), "/spec"),
            _ => {
                return Err(ApiError::invalid(
                    InvalidKind::Spec,
                    "",
                    "give exactly one of preset or spec",
                ));
            }
        };
        let overrides = SpecOverrides {
            trials: self.trials,
            seed: self.seed,
            levels: self.levels.clone(),
            methods: self.methods.clone(),
        };
        // An error at an override's field points at the override, others into the spec.
        let overridden = |pointer: &str| match pointer {
            "/trials" | "/runs" => self.trials.is_some(),
            "/seed" => self.seed.is_some(),
            "/levels" => self.levels.is_some(),
            p => p.starts_with("/methods") && self.methods.is_some(),
        };
        let spec = spec
            .with_overrides_with(&overrides, datasets)
            .map_err(|e| {
                let under = if overridden(&e.pointer) { "" } else { base };
                spec_error(e, under)
            })?;
        spec.validate_with(datasets)
            .map_err(|e| spec_error(e, base))?;
        Ok(spec)
    }
}

/// Rejects a spec with more trials per level (runs per subset) than `--max-trials-per-sweep`.
fn check_trials(
    request: &ExperimentRequest,
    spec: &ExperimentSpec,
    limits: &Limits,
) -> Result<(), ApiError> {
    let (trials, field) = match spec {
        ExperimentSpec::Sensitivity(s) => (s.trials, "trials"),
        ExperimentSpec::SyntheticReconstruction(s) => (s.trials, "trials"),
        ExperimentSpec::RealReconstruction(s) => (s.runs, "runs"),
    };
    if trials <= limits.max_trials_per_sweep {
        return Ok(());
    }
    let pointer = match (&request.spec, request.trials) {
        (Some(_), None) => format!("/spec/{field}"),
        _ => "/trials".to_owned(),
    };
    Err(ApiError::invalid(
        InvalidKind::Limit,
        pointer,
        format!(
            "{trials} {field} exceed the limit of {}",
            limits.max_trials_per_sweep
        ),
    ))
}

/// Starts a sweep: `202 Accepted`, `Location: /v1/jobs/{id}`; the job's result is the
/// experiment result document (`ExperimentResult`) and its figures are SVG.
#[utoipa::path(post, path = "/v1/experiments", tag = "experiments",
    request_body = ExperimentRequest,
    params(("Idempotency-Key" = Option<String>, Header, min_length = 1, max_length = 255,
        pattern = r"^[!-~]([ -~]*[!-~])?$",
        description = "a key of the client's choosing (draft-ietf-httpapi-idempotency-key-header), \
        as is or as a quoted string: the same key with the same body within the retention \
        (`--idempotency-retention`, default 24 h) answers with the job of the first request")),
    responses((status = 202, description = "job accepted", body = crate::api::dto::job::JobDto,
               headers(("Location" = String, description = "/v1/jobs/{id}"))),
        problems::ExperimentSubmission, problems::Unauthorized,
        problems::QueueFull, problems::InsufficientStorage,
        problems::StoreUnavailable, problems::Internal),
    security((), ("bearer" = [])))]
pub async fn submit_experiment(
    State(state): State<AppState>,
    headers: SubmissionHeaders,
    ApiJson(mut request): ApiJson<ExperimentRequest>,
) -> Result<axum::response::Response, ApiError> {
    let limits = state.limits;
    let datasets = state.datasets.clone();
    let meta = request.take_meta();
    submit_checked(&state, ExperimentJob::NAME, headers, meta, move || {
        check_experiment(&request, &datasets, &limits)
    })
    .await
}

/// What an experiment job's submission checks (a new one or a rerun): the resolved spec,
/// the job's input.
pub(super) fn check_experiment(
    request: &ExperimentRequest,
    datasets: &Datasets,
    limits: &Limits,
) -> Result<ExperimentSpec, ApiError> {
    let spec = request.resolve(&datasets.source())?;
    check_trials(request, &spec, limits)?;
    Ok(spec)
}

/// Every preset: one per paper figure and the extra variants, with caption and full spec.
#[utoipa::path(get, path = "/v1/experiments/presets", tag = "experiments",
    responses((status = 200, description = "the presets", body = Vec<Preset>),
        problems::Internal))]
pub async fn list_presets() -> Json<Vec<Preset>> {
    Json(presets())
}
