//! Shared state of the handlers.

use std::sync::Arc;

use super::budget::PointBudget;
use super::config::Limits;
use super::metrics::Metrics;
use super::usecase::datasets::Datasets;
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
}
