//! Shared state of the handlers.

use std::sync::Arc;
use std::time::Duration;

use super::budget::PointBudget;
use super::config::{ConnectionLimits, Limits};
use super::metrics::Metrics;
use super::usecase::datasets::Datasets;
use super::usecase::submit::Submitter;
use super::webhooks::WebhookAllow;
use crate::jobs::JobService;

/// What every handler can reach; cheap to clone.
#[derive(Debug, Clone)]
pub struct AppState {
    pub limits: Limits,
    pub jobs: Arc<dyn JobService>,
    pub metrics: Arc<Metrics>,
    /// Points in flight across `POST /v1/triangulate` requests.
    pub budget: Arc<PointBudget>,
    /// The bundled and the uploaded datasets.
    pub datasets: Datasets,
    /// The configuration `GET /v1/info` reports.
    pub service: Arc<ServiceFacts>,
    /// How long a submission's `Idempotency-Key` keeps answering with its job.
    pub idempotency_retention: Duration,
    /// Where a job's notification may be posted.
    pub webhook_allow: Arc<WebhookAllow>,
}

impl AppState {
    /// Submits jobs to [`AppState::jobs`] with the configured key retention.
    pub fn submitter(&self) -> Submitter {
        Submitter {
            jobs: Arc::clone(&self.jobs),
            retention: self.idempotency_retention,
            workers: self.service.workers,
        }
    }
}

/// The parts of the configuration the handlers report but do not act on.
#[derive(Debug, Clone, PartialEq)]
pub struct ServiceFacts {
    /// `file` or `postgres`.
    pub store: &'static str,
    pub workers: usize,
    pub connections: ConnectionLimits,
    /// Whether any bearer token is configured.
    pub tokens: bool,
    pub metrics_public: bool,
    pub cors_origins: Vec<String>,
}
