//! Configuration of the service: where it listens, where it stores jobs, its limits.
//!
//! `trilab serve` fills it from flags and environment variables (see `docs/api.md`).

use std::net::SocketAddr;
use std::path::PathBuf;
use std::time::Duration;

pub use super::auth::{ApiToken, Scopes};
pub use super::server::ConnectionLimits;
pub use super::webhooks::{AllowEntry, WebhookAllow, WebhookOptions};

/// Everything [`super::App::build`] needs.
#[derive(Debug, Clone)]
pub struct Config {
    /// Address to listen on; port 0 picks a free port (tests).
    pub bind: SocketAddr,
    /// Directory of the file job store (created if missing); unused with `database_url`.
    pub data_dir: PathBuf,
    /// A `postgres://` URL: jobs live in that database, shared with every replica started
    /// on it (see `docs/scale-out.md`), instead of in `data_dir`.
    pub database_url: Option<String>,
    /// With a database: how long claimed work stays this replica's without a renewal
    /// (a replica that died loses its work to the others after this long).
    pub lease: Duration,
    /// Accepted bearer tokens; when there is any, requests need one with the scope they
    /// ask for (see [`super::auth`]).
    pub tokens: Vec<ApiToken>,
    /// With tokens: whether `GET /metrics` stays open (a scraper without a token).
    pub metrics_public: bool,
    /// Origins allowed to call the API from a browser (CORS); empty turns CORS off.
    pub cors_origins: Vec<String>,
    /// How many jobs run at once; 0 accepts and stores jobs without running them (an API-only
    /// replica).
    pub workers: usize,
    pub limits: Limits,
    /// Header and body read timeouts and the cap on open connections.
    pub connections: ConnectionLimits,
    /// How long a submission's `Idempotency-Key` keeps answering with its job.
    pub idempotency_retention: Duration,
    /// When set, a finished job is deleted once it has been finished this long.
    pub job_retention: Option<Duration>,
    /// Where notifications may go and how they are retried.
    pub webhooks: WebhookOptions,
}

impl Config {
    /// Defaults on a given address and data directory.
    pub fn new(bind: SocketAddr, data_dir: impl Into<PathBuf>) -> Self {
        Self {
            bind,
            data_dir: data_dir.into(),
            database_url: None,
            lease: DEFAULT_LEASE,
            tokens: Vec::new(),
            metrics_public: false,
            cors_origins: Vec::new(),
            workers: default_workers(),
            limits: Limits::default(),
            connections: ConnectionLimits::default(),
            idempotency_retention: DEFAULT_IDEMPOTENCY_RETENTION,
            job_retention: None,
            webhooks: WebhookOptions::default(),
        }
    }
}

/// Default [`Config::idempotency_retention`]: 24 hours.
pub const DEFAULT_IDEMPOTENCY_RETENTION: Duration = Duration::from_secs(24 * 60 * 60);

/// Default [`Config::lease`].
pub const DEFAULT_LEASE: Duration = Duration::from_secs(30);

/// One worker per core, at least one.
pub fn default_workers() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Request and queue limits; every one has a safe default and a flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Largest request body, bytes (413 above). Default 64 MiB (a 100 000-point request is
    /// about 10 MB).
    pub max_body_bytes: usize,
    /// Points per triangulation or reconstruction request (422 above). Default 1 000 000.
    pub max_points: usize,
    /// Observations per point, and cameras per request (422 above). Default 1 000.
    pub max_views_per_point: usize,
    /// Trials per level of an experiment sweep (422 above). Default 100 000.
    pub max_trials_per_sweep: usize,
    /// Jobs waiting to run (429 above). Default 64.
    pub max_queued_jobs: usize,
    /// Cameras per reconstruction request (422 above). Every pair is estimated, so the work
    /// grows with the square of this. Default 64.
    pub max_reconstruction_cameras: usize,
    /// Points of concurrent `POST /v1/triangulate` requests being computed at once (503
    /// with `Retry-After` above; a single request above it is a 422). Default 2 000 000.
    pub max_points_in_flight: usize,
    /// Time a `POST /v1/triangulate` request may compute, counted from when its body was
    /// parsed (503 `/problems/time-budget-exceeded` past it; the work stops within a chunk
    /// of points). Default 60 s.
    pub triangulate_time_budget: Duration,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_body_bytes: 64 * 1024 * 1024,
            max_points: 1_000_000,
            max_views_per_point: 1_000,
            max_trials_per_sweep: 100_000,
            max_queued_jobs: 64,
            max_reconstruction_cameras: 64,
            max_points_in_flight: 2_000_000,
            triangulate_time_budget: Duration::from_secs(60),
        }
    }
}
