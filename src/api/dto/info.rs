//! `GET /v1/info`: what this server is, runs and accepts.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

/// The server's build, configuration and queue, for clients that plan their requests.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[schema(example = json!({
    "version": "0.1.0",
    "build": {"profile": "release", "target": "x86_64-linux", "commit": null,
              "features": ["service"]},
    "store": "file",
    "workers": 2,
    "queue": {"queued": 0, "running": 1, "max_queued": 64, "mean_run_s": 0.84},
    "limits": {"max_body_bytes": 67108864, "max_points": 1000000,
               "max_views_per_point": 1000, "max_trials_per_sweep": 100000,
               "max_reconstruction_cameras": 64, "max_points_in_flight": 2000000,
               "triangulate_time_budget_s": 60.0, "header_read_timeout_s": 30.0,
               "body_read_timeout_s": 120.0, "max_connections": 1024},
    "methods": ["midpoint", "irmp", "dlt", "l2", "l1", "lindstrom", "angular-l1",
                "angular-l2", "angular-linf", "wmidpoint", "uncertainty", "linf"],
    "job_kinds": ["experiment", "reconstruction", "triangulation"],
    "formats": {"exports": ["json", "csv", "ply", "ply-ascii", "colmap", "arrow"],
                "request_encodings": ["gzip", "br", "zstd"],
                "response_encodings": ["gzip", "br", "zstd"]},
    "auth": {"tokens": false, "scopes": ["read", "write"], "metrics_public": false,
             "cors_origins": []}
}))]
pub struct InfoDto {
    /// The crate version, e.g. `0.1.0`.
    pub version: String,
    pub build: BuildDto,
    /// Where jobs are kept: `file` (a data directory) or `postgres` (shared by replicas).
    #[schema(example = "file")]
    pub store: String,
    /// Jobs this server runs at once (0: it stores jobs for other replicas to run).
    pub workers: usize,
    pub queue: QueueDto,
    pub limits: LimitsDto,
    /// Triangulation method ids, as `methods` takes them.
    pub methods: Vec<String>,
    /// Job kinds, as `GET /v1/jobs?kind=` takes them.
    pub job_kinds: Vec<String>,
    pub formats: FormatsDto,
    pub auth: AuthDto,
}

/// How the running binary was built.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct BuildDto {
    /// `release` or `debug`.
    #[schema(example = "release")]
    pub profile: String,
    /// The target architecture and operating system, e.g. `x86_64-linux`.
    #[schema(example = "x86_64-linux")]
    pub target: String,
    /// The source commit, when the build was given one (`TRILAB_BUILD_COMMIT` at build time).
    pub commit: Option<String>,
    /// Cargo features compiled in.
    pub features: Vec<String>,
}

/// Jobs waiting and running, over every replica of the store.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct QueueDto {
    pub queued: usize,
    pub running: usize,
    /// Jobs that may wait before submissions get 429.
    pub max_queued: usize,
    /// The mean run time of the jobs this server finished recently, seconds (absent before
    /// the first).
    pub mean_run_s: Option<f64>,
}

/// Every configured limit, with the status a request over it gets.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct LimitsDto {
    /// Largest request body after decompression, bytes (413).
    pub max_body_bytes: usize,
    /// Points per triangulation or reconstruction request (422).
    pub max_points: usize,
    /// Observations per point and cameras per request (422).
    pub max_views_per_point: usize,
    /// Trials per level of an experiment sweep (422).
    pub max_trials_per_sweep: usize,
    /// Cameras per reconstruction request (422).
    pub max_reconstruction_cameras: usize,
    /// Points of concurrent `POST /v1/triangulate` requests computed at once (503).
    pub max_points_in_flight: usize,
    /// Seconds a `POST /v1/triangulate` request may compute (503).
    pub triangulate_time_budget_s: f64,
    /// Seconds for a request's headers to arrive.
    pub header_read_timeout_s: f64,
    /// Seconds for a request's body to arrive (408).
    pub body_read_timeout_s: f64,
    /// Connections open at once.
    pub max_connections: usize,
}

/// Formats and codings the server reads and writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct FormatsDto {
    /// `format=` values of job result downloads.
    pub exports: Vec<String>,
    /// `Content-Encoding` values of request bodies (besides `identity`).
    pub request_encodings: Vec<String>,
    /// `Accept-Encoding` codings of responses (event streams are never compressed).
    pub response_encodings: Vec<String>,
}

/// What requests need a bearer token.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct AuthDto {
    /// Whether any token is configured.
    pub tokens: bool,
    /// The scope reads need when tokens are configured (`read`), writes (`write`).
    pub scopes: Vec<String>,
    /// Whether `GET /metrics` is open without a token.
    pub metrics_public: bool,
    /// Origins allowed by CORS (empty: CORS is off).
    pub cors_origins: Vec<String>,
}
