//! The app as a value: [`App::build`] opens the store, starts the job workers and binds the
//! listener (and the retention sweep, with `--job-retention`); [`App::run_until`] serves
//! until a shutdown signal, then stops gracefully.

use std::future::Future;
use std::net::SocketAddr;
use std::sync::Arc;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use tokio::net::TcpListener;
use tower_http::timeout::RequestBodyDeadlineLayer;
use utoipa::OpenApi;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;
use utoipa_swagger_ui::SwaggerUi;

use super::auth::Access;
use super::budget::PointBudget;
use super::config::{Config, ConnectionLimits, Limits};
use super::cors::cors;
use super::dto::job::JobDto;
use super::encoding;
use super::error::{method_not_allowed, not_found};
use super::extract::{BodyLimit, BodyReadTimeout};
use super::kinds::experiment::ExperimentJob;
use super::kinds::reconstruction::ReconstructionJob;
use super::kinds::triangulation::TriangulationJob;
use super::metrics::{self, Metrics};
use super::openapi::{ApiDoc, name_experiment_variants};
use super::openapi_auth::secure_operations;
use super::openapi_links::link_jobs;
use super::openapi_rules::state_rules;
use super::request_context::request_context;
use super::routes::{
    datasets, experiments, imports, jobs, methods, reconstructions, reruns, system, triangulate,
};
use super::server;
use super::state::{AppState, ServiceFacts};
use super::usecase::datasets::Datasets;
use super::webhooks::{Deliverer, RenderJob};
use crate::jobs::{
    DatasetStore, FileStore, JobKind, JobQueue, JobService, JobStore, PgStore, RetentionSweep,
    SharedQueue, SharedQueueConfig, StoreError,
};

/// Why the app could not start.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("cannot bind {address}: {source}")]
    Bind {
        address: SocketAddr,
        source: std::io::Error,
    },
    #[error("cannot open the job store: {0}")]
    Store(#[from] StoreError),
}

/// A bound, ready-to-serve trilab service.
#[derive(Debug)]
pub struct App {
    listener: TcpListener,
    router: Router,
    jobs: Arc<dyn JobService>,
    budget: Arc<PointBudget>,
    metrics: Arc<Metrics>,
    connections: ConnectionLimits,
    address: SocketAddr,
    /// Deletes finished jobs past `--job-retention`, when set.
    retention: Option<RetentionSweep>,
    /// Posts the notifications of ended jobs.
    deliverer: Deliverer,
}

/// The routes with their spec (state still to be provided).
fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::with_openapi(ApiDoc::openapi())
        .routes(routes!(system::health))
        .routes(routes!(system::ready))
        .routes(routes!(system::metrics))
        .routes(routes!(system::info))
        .routes(routes!(methods::list_methods))
        .routes(routes!(triangulate::triangulate))
        .routes(routes!(triangulate::submit_triangulation))
        .routes(routes!(imports::import_colmap))
        .routes(routes!(reconstructions::submit_reconstruction))
        .routes(routes!(experiments::submit_experiment))
        .routes(routes!(experiments::list_presets))
        .routes(routes!(datasets::list_datasets, datasets::upload_dataset))
        .routes(routes!(datasets::get_dataset, datasets::delete_dataset))
        .routes(routes!(jobs::list_jobs))
        .routes(routes!(jobs::get_job, jobs::delete_job))
        .routes(routes!(jobs::get_result))
        .routes(routes!(jobs::list_figures))
        .routes(routes!(jobs::get_figure))
        .routes(routes!(jobs::get_report))
        .routes(routes!(jobs::job_events))
        .routes(routes!(jobs::cancel_job))
        .routes(routes!(reruns::get_input))
        .routes(routes!(reruns::rerun_job))
}

/// The OpenAPI document served at `/openapi.json` and committed as `openapi/openapi.json`.
pub fn openapi() -> serde_json::Value {
    document(api_router().into_openapi())
}

/// The routes' own description completed: experiment variants named, the rules JSON Schema
/// can state about the requests, and the links from each job to its operations.
fn document(mut spec: utoipa::openapi::OpenApi) -> serde_json::Value {
    allow_experiment_tags(&mut spec);
    name_experiment_variants(&mut spec);
    // utoipa's document holds strings, maps and numbers only: it always serialises.
    let mut document = serde_json::to_value(&spec).unwrap_or_default();
    let preset_ids: Vec<String> = crate::experiments::presets()
        .into_iter()
        .map(|preset| preset.id)
        .collect();
    state_rules(&mut document, &preset_ids);
    link_jobs(&mut document);
    secure_operations(&mut document);
    document
}

/// The experiment specs are internally tagged (`kind` sits beside the variant's fields), which
/// utoipa renders as `allOf: [Variant, {kind}]`; the variant's `additionalProperties: false`
/// (from `deny_unknown_fields`) would then reject the `kind` of every valid document. The
/// server still rejects unknown fields; the published schema just stops contradicting it.
fn allow_experiment_tags(spec: &mut utoipa::openapi::OpenApi) {
    use utoipa::openapi::{RefOr, schema::Schema};
    let Some(components) = spec.components.as_mut() else {
        return;
    };
    for name in [
        "SensitivitySpec",
        "ReconstructionSpec",
        "RealReconstructionSpec",
    ] {
        if let Some(RefOr::T(Schema::Object(object))) = components.schemas.get_mut(name) {
            object.additional_properties = None;
        }
    }
}

/// The job kinds this build runs.
fn kinds(limits: Limits, datasets: &Datasets) -> Vec<Arc<dyn JobKind>> {
    vec![
        Arc::new(TriangulationJob { limits }),
        Arc::new(ExperimentJob {
            datasets: datasets.clone(),
        }),
        Arc::new(ReconstructionJob { limits }),
    ]
}

/// The queue of `config` and the datasets in the same store: shared through PostgreSQL, or
/// in this process on the file store.
async fn jobs(config: &Config) -> Result<(Arc<dyn JobService>, Datasets), BuildError> {
    let max_queued = config.limits.max_queued_jobs;
    let runtime = tokio::runtime::Handle::current();
    Ok(match &config.database_url {
        Some(url) => {
            // Requests, events streams and each worker's renewals share the pool.
            let connections = u32::try_from(2 * config.workers + 10).unwrap_or(u32::MAX);
            let pg = PgStore::connect(url, connections).await?;
            let datasets = Datasets::new(Arc::new(pg.clone()), runtime);
            let shared = SharedQueueConfig {
                workers: config.workers,
                max_queued,
                lease: config.lease,
            };
            let kinds = kinds(config.limits, &datasets);
            (SharedQueue::start(pg, kinds, shared), datasets)
        }
        None => {
            let files = FileStore::open(&config.data_dir)?;
            let datasets: Arc<dyn DatasetStore> = Arc::new(files.clone());
            let datasets = Datasets::new(datasets, runtime);
            let store: Arc<dyn JobStore> = Arc::new(files);
            let kinds = kinds(config.limits, &datasets);
            let queue = JobQueue::start(store, kinds, config.workers, max_queued).await?;
            (queue, datasets)
        }
    })
}

impl App {
    /// Opens the store (the database of `config.database_url`, else the file store in
    /// `config.data_dir`, re-queueing its unfinished jobs), starts the workers and binds
    /// `config.bind`.
    pub async fn build(config: Config) -> Result<Self, BuildError> {
        let (jobs, datasets) = jobs(&config).await?;
        let retention = config
            .job_retention
            .map(|retention| RetentionSweep::start(Arc::clone(jobs.store()), retention));
        let render: RenderJob = Arc::new(|record| serde_json::to_vec(&JobDto::from(record)));
        let deliverer = Deliverer::start(Arc::clone(jobs.store()), config.webhooks.clone(), render);
        let budget = Arc::new(PointBudget::new(config.limits.max_points_in_flight));
        let metrics = Arc::new(Metrics::default());
        let service = ServiceFacts {
            store: if config.database_url.is_some() {
                "postgres"
            } else {
                "file"
            },
            workers: config.workers,
            connections: config.connections,
            tokens: !config.tokens.is_empty(),
            metrics_public: config.metrics_public,
            cors_origins: config.cors_origins.clone(),
        };
        let state = AppState {
            limits: config.limits,
            jobs: Arc::clone(&jobs),
            metrics: Arc::clone(&metrics),
            budget: Arc::clone(&budget),
            datasets,
            service: Arc::new(service),
            idempotency_retention: config.idempotency_retention,
            webhook_allow: Arc::new(config.webhooks.allow.clone()),
        };
        let router = router(state, &config);
        let listener = TcpListener::bind(config.bind)
            .await
            .map_err(|source| BuildError::Bind {
                address: config.bind,
                source,
            })?;
        let address = listener.local_addr().map_err(|source| BuildError::Bind {
            address: config.bind,
            source,
        })?;
        Ok(Self {
            listener,
            router,
            jobs,
            budget,
            metrics,
            connections: config.connections,
            address,
            retention,
            deliverer,
        })
    }

    pub fn port(&self) -> u16 {
        self.address.port()
    }

    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// The budget of points in flight of `POST /v1/triangulate`, shared with the handlers.
    pub fn point_budget(&self) -> Arc<PointBudget> {
        Arc::clone(&self.budget)
    }

    /// Serves until `signal` completes, then stops accepting connections, lets open requests
    /// finish, and stops the job workers (interrupted jobs run again at the next start).
    pub async fn run_until(
        self,
        signal: impl Future<Output = ()> + Send + 'static,
    ) -> std::io::Result<()> {
        tracing::info!(address = %self.address, "listening");
        let stats = Arc::clone(&self.metrics.connections);
        server::serve(self.listener, self.router, self.connections, stats, signal).await;
        if let Some(retention) = self.retention {
            retention.stop().await;
        }
        tracing::info!("stopping job workers");
        self.jobs.shutdown().await;
        self.deliverer.stop().await;
        Ok(())
    }
}

fn router(state: AppState, config: &Config) -> Router {
    let (api, spec) = api_router().split_for_parts();
    let document = document(spec);
    let metrics = Arc::clone(&state.metrics);
    let mut router = api
        .with_state(state)
        .merge(SwaggerUi::new("/docs").external_url_unchecked("/openapi.json", document))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(axum::middleware::from_fn(
            super::detached::run_submissions_detached,
        ));
    let access = Access {
        tokens: config.tokens.clone().into(),
        metrics_public: config.metrics_public,
    };
    router = router.layer(axum::middleware::from_fn_with_state(
        access,
        super::auth::require_token,
    ));
    let router = router
        .layer(encoding::decompression())
        .layer(axum::middleware::from_fn(encoding::check_content_encoding))
        .layer(axum::middleware::from_fn_with_state(
            config.limits.max_body_bytes,
            super::body_limit::reject_declared_oversize,
        ))
        .layer(axum::middleware::from_fn_with_state(
            metrics,
            metrics::track,
        ))
        .layer(DefaultBodyLimit::max(config.limits.max_body_bytes))
        .layer(axum::Extension(BodyLimit(config.limits.max_body_bytes)))
        .layer(RequestBodyDeadlineLayer::new(
            config.connections.body_read_timeout,
        ))
        .layer(axum::Extension(BodyReadTimeout(
            config.connections.body_read_timeout,
        )))
        .layer(axum::middleware::from_fn(request_context))
        .layer(encoding::compression());
    // Outermost: a preflight is answered before authentication.
    match cors(&config.cors_origins) {
        Some(layer) => router.layer(layer),
        None => router,
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    /// The problem responses each handler declares agree with what every operation shares:
    /// the 500, the extractor's rejections of a JSON body and the bearer token middleware
    /// (every path but the open ones).
    #[test]
    fn handlers_declare_the_shared_problem_responses() {
        let spec = super::openapi();
        for (path, item) in spec["paths"].as_object().unwrap() {
            for (method, operation) in item.as_object().unwrap() {
                let declares = |status: &str| operation["responses"].get(status).is_some();
                let at = format!("{method} {path}");
                assert!(declares("500"), "{at}");
                let has_body = operation.get("requestBody").is_some();
                for status in ["400", "413", "415", "422"] {
                    assert!(!has_body || declares(status), "{at} {status}");
                }
                let guarded = !super::super::auth::is_open(path, false);
                assert_eq!(declares("401"), guarded, "{at}");
                assert_eq!(declares("403"), guarded, "{at}");
                let security = guarded.then(|| json!([{}, {"bearer": []}]));
                assert_eq!(operation.get("security").cloned(), security, "{at}");
            }
        }
        assert!(spec["components"]["securitySchemes"]["bearer"].is_object());
    }
}
