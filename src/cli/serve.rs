//! `trilab serve`: the HTTP service, configured by flags or environment variables.

use std::net::SocketAddr;
use std::path::PathBuf;

use std::time::Duration;

use trilab::api::config::{
    AllowEntry, ApiToken, ConnectionLimits, DEFAULT_IDEMPOTENCY_RETENTION, DEFAULT_LEASE,
    WebhookAllow, WebhookOptions,
};
use trilab::api::{App, Config, Limits};

use crate::cli::output::CliError;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Address to listen on.
    #[arg(long, env = "TRILAB_BIND", default_value = "127.0.0.1:8080")]
    bind: SocketAddr,
    /// Directory of the job store (created if missing); unused with --database-url.
    #[arg(long, env = "TRILAB_DATA_DIR", default_value = "trilab-data")]
    data_dir: PathBuf,
    /// PostgreSQL URL (`postgres://user@host:port/db`): keep jobs there, shared with every
    /// replica on the same database, instead of in --data-dir.
    #[arg(long, env = "DATABASE_URL", hide_env_values = true)]
    database_url: Option<String>,
    /// With --database-url: seconds claimed work stays this replica's without a renewal
    /// (a replica that died loses its work to the others after this long).
    #[arg(long, env = "TRILAB_LEASE_SECONDS", default_value_t = DEFAULT_LEASE.as_secs_f64(),
          value_parser = lease_seconds)]
    lease_seconds: f64,
    /// Accepted bearer token, `SECRET` (read and write) or `SCOPES:SECRET` with SCOPES
    /// `read`, `write` or `read,write`; repeat it (or separate tokens by spaces in the
    /// variable) to accept several at once. With any, every request but health, readiness
    /// and the API description needs one.
    #[arg(long = "api-token", env = "TRILAB_API_TOKEN", hide_env_values = true,
          value_delimiter = ' ', value_parser = clap::value_parser!(ApiToken))]
    api_tokens: Vec<ApiToken>,
    /// A file of accepted tokens, one per line in the syntax of --api-token (blank lines and
    /// lines starting with # are skipped).
    #[arg(long, env = "TRILAB_API_TOKEN_FILE")]
    api_token_file: Option<PathBuf>,
    /// With tokens: leave GET /metrics open to a scraper without one.
    #[arg(long, env = "TRILAB_METRICS_PUBLIC")]
    metrics_public: bool,
    /// An origin (`https://app.example.com`) browsers may call the API from (CORS);
    /// repeat it for several. Without one CORS is off.
    #[arg(long = "cors-origin", env = "TRILAB_CORS_ORIGINS", value_delimiter = ' ',
          value_parser = cors_origin)]
    cors_origins: Vec<String>,
    /// Log lines as `text` or as `json` (one object per line).
    #[arg(long, env = "TRILAB_LOG_FORMAT", default_value = "text")]
    log_format: LogFormat,
    /// Jobs run at once (0: accept and store jobs without running them). Default: one per core.
    #[arg(long, env = "TRILAB_WORKERS")]
    workers: Option<usize>,
    /// Largest request body, bytes.
    #[arg(long, env = "TRILAB_MAX_BODY_BYTES", default_value_t = Limits::default().max_body_bytes)]
    max_body_bytes: usize,
    /// Points per triangulation or reconstruction request.
    #[arg(long, env = "TRILAB_MAX_POINTS", default_value_t = Limits::default().max_points)]
    max_points: usize,
    /// Observations per point, and cameras per request.
    #[arg(long, env = "TRILAB_MAX_VIEWS_PER_POINT", default_value_t = Limits::default().max_views_per_point)]
    max_views_per_point: usize,
    /// Trials per level of an experiment sweep.
    #[arg(long, env = "TRILAB_MAX_TRIALS_PER_SWEEP", default_value_t = Limits::default().max_trials_per_sweep)]
    max_trials_per_sweep: usize,
    /// Jobs waiting to run before submissions get 429.
    #[arg(long, env = "TRILAB_MAX_QUEUED_JOBS", default_value_t = Limits::default().max_queued_jobs)]
    max_queued_jobs: usize,
    /// Cameras per reconstruction request (every pair is estimated).
    #[arg(long, env = "TRILAB_MAX_RECONSTRUCTION_CAMERAS", default_value_t = Limits::default().max_reconstruction_cameras)]
    max_reconstruction_cameras: usize,
    /// Points of concurrent synchronous triangulations computed at once (503 above).
    #[arg(long, env = "TRILAB_MAX_POINTS_IN_FLIGHT", default_value_t = Limits::default().max_points_in_flight)]
    max_points_in_flight: usize,
    /// Seconds a synchronous triangulation may compute before a 503.
    #[arg(long, env = "TRILAB_TRIANGULATE_TIME_BUDGET", value_parser = positive_seconds,
          default_value_t = Limits::default().triangulate_time_budget.as_secs_f64())]
    triangulate_time_budget: f64,
    /// Seconds for a request's headers to arrive (also the idle time of a kept-alive
    /// connection).
    #[arg(long, env = "TRILAB_HEADER_READ_TIMEOUT", value_parser = positive_seconds,
          default_value_t = ConnectionLimits::default().header_read_timeout.as_secs_f64())]
    header_read_timeout: f64,
    /// Seconds for a request's whole body to arrive (408 after).
    #[arg(long, env = "TRILAB_BODY_READ_TIMEOUT", value_parser = positive_seconds,
          default_value_t = ConnectionLimits::default().body_read_timeout.as_secs_f64())]
    body_read_timeout: f64,
    /// Connections open at once; more wait to be accepted.
    #[arg(long, env = "TRILAB_MAX_CONNECTIONS", value_parser = clap::value_parser!(u32).range(1..),
          default_value_t = ConnectionLimits::default().max_connections as u32)]
    max_connections: u32,
    /// Seconds an Idempotency-Key keeps answering a repeated submission with its job.
    #[arg(long, env = "TRILAB_IDEMPOTENCY_RETENTION", value_parser = positive_seconds,
          default_value_t = DEFAULT_IDEMPOTENCY_RETENTION.as_secs_f64())]
    idempotency_retention: f64,
    /// Seconds after which a finished job is deleted with its files (default: kept).
    #[arg(long, env = "TRILAB_JOB_RETENTION", value_parser = positive_seconds)]
    job_retention: Option<f64>,
    /// Where job notifications may be posted: a host name (`hooks.example.com`), `*.` and a
    /// domain for its subdomains, an IP address or a CIDR network (`10.0.0.0/8`); repeat it
    /// or separate entries by spaces. Without any, a submission with `notify` is a 422.
    #[arg(long = "webhook-allow", env = "TRILAB_WEBHOOK_ALLOW", value_delimiter = ' ',
          value_parser = clap::value_parser!(AllowEntry))]
    webhook_allow: Vec<AllowEntry>,
    /// Attempts to deliver a notification, the first included.
    #[arg(long, env = "TRILAB_WEBHOOK_ATTEMPTS", value_parser = clap::value_parser!(u32).range(1..=100),
          default_value_t = WebhookOptions::default().attempts)]
    webhook_attempts: u32,
    /// Seconds one delivery attempt may take.
    #[arg(long, env = "TRILAB_WEBHOOK_TIMEOUT", value_parser = positive_seconds,
          default_value_t = WebhookOptions::default().timeout.as_secs_f64())]
    webhook_timeout: f64,
    /// Seconds before the second attempt; each later wait doubles (up to 10 minutes).
    #[arg(long, env = "TRILAB_WEBHOOK_BACKOFF", value_parser = positive_seconds,
          default_value_t = WebhookOptions::default().first_backoff.as_secs_f64())]
    webhook_backoff: f64,
}

/// How log lines are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum LogFormat {
    Text,
    Json,
}

fn cors_origin(text: &str) -> Result<String, String> {
    trilab::api::parse_origin(text)
}

/// The tokens of a token file, with the line of the first that does not parse.
fn read_tokens(path: &std::path::Path) -> Result<Vec<ApiToken>, CliError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        CliError::from(format!(
            "cannot read the token file {}: {e}",
            path.display()
        ))
    })?;
    text.lines()
        .enumerate()
        .map(|(i, line)| (i, line.trim()))
        .filter(|(_, line)| !line.is_empty() && !line.starts_with('#'))
        .map(|(i, line)| {
            line.parse::<ApiToken>()
                .map_err(|e| CliError::from(format!("{} line {}: {e}", path.display(), i + 1)))
        })
        .collect()
}

/// A positive, finite number of seconds.
fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(seconds) if seconds.is_finite() && seconds > 0.0 && seconds < 1e9 => Ok(seconds),
        _ => Err(format!("'{text}' is not a positive number of seconds")),
    }
}

/// A lease of at least one second (renewals come several times per lease).
fn lease_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(seconds) if seconds.is_finite() && seconds >= 1.0 => Ok(seconds),
        _ => Err(format!("'{text}' is not a number of seconds >= 1")),
    }
}

impl Args {
    fn config(self) -> Result<Config, CliError> {
        let mut config = Config::new(self.bind, self.data_dir);
        config.tokens = self.api_tokens;
        if let Some(path) = &self.api_token_file {
            config.tokens.extend(read_tokens(path)?);
        }
        config.metrics_public = self.metrics_public;
        config.cors_origins = self.cors_origins;
        config.database_url = self.database_url.filter(|u| !u.is_empty());
        config.lease = Duration::from_secs_f64(self.lease_seconds);
        if let Some(workers) = self.workers {
            config.workers = workers;
        }
        config.limits = Limits {
            max_body_bytes: self.max_body_bytes,
            max_points: self.max_points,
            max_views_per_point: self.max_views_per_point,
            max_trials_per_sweep: self.max_trials_per_sweep,
            max_queued_jobs: self.max_queued_jobs,
            max_reconstruction_cameras: self.max_reconstruction_cameras,
            max_points_in_flight: self.max_points_in_flight,
            triangulate_time_budget: Duration::from_secs_f64(self.triangulate_time_budget),
        };
        config.idempotency_retention = Duration::from_secs_f64(self.idempotency_retention);
        config.job_retention = self.job_retention.map(Duration::from_secs_f64);
        config.webhooks = WebhookOptions {
            allow: WebhookAllow {
                entries: self.webhook_allow,
            },
            attempts: self.webhook_attempts,
            timeout: Duration::from_secs_f64(self.webhook_timeout),
            first_backoff: Duration::from_secs_f64(self.webhook_backoff),
            ..WebhookOptions::default()
        };
        config.connections = ConnectionLimits {
            header_read_timeout: Duration::from_secs_f64(self.header_read_timeout),
            body_read_timeout: Duration::from_secs_f64(self.body_read_timeout),
            max_connections: self.max_connections as usize,
        };
        Ok(config)
    }
}

pub fn run(args: Args) -> Result<(), CliError> {
    use std::io::IsTerminal;
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    let logs = tracing_subscriber::fmt().with_env_filter(filter);
    match args.log_format {
        LogFormat::Text => logs.with_ansi(std::io::stdout().is_terminal()).init(),
        // The span fields (the request id, the route) sit beside each line's own.
        LogFormat::Json => logs
            .json()
            .flatten_event(true)
            .with_current_span(true)
            .with_span_list(false)
            .init(),
    }
    let config = args.config()?;
    let runtime = tokio::runtime::Runtime::new()?;
    runtime.block_on(async move {
        let shutdown = shutdown_signal();
        let app = App::build(config).await?;
        app.run_until(shutdown).await?;
        Ok(())
    })
}

/// Completes on SIGTERM or Ctrl-C (SIGINT). On Unix the handlers are installed when this is
/// called, not when the future is first polled (the server polls it on a task of its own, which a
/// loaded machine may start after the first requests were served): a signal sent once the
/// server has announced its address always stops it gracefully.
fn shutdown_signal() -> impl Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    let (terminate, interrupt) = {
        use tokio::signal::unix::{SignalKind, signal};
        let listen = |kind: SignalKind, name: &str| {
            signal(kind)
                .inspect_err(|error| tracing::warn!(%error, "cannot listen for {name}"))
                .ok()
        };
        (
            listen(SignalKind::terminate(), "SIGTERM"),
            listen(SignalKind::interrupt(), "SIGINT"),
        )
    };
    async move {
        #[cfg(unix)]
        {
            let received = |signal: Option<tokio::signal::unix::Signal>| async move {
                match signal {
                    Some(mut signal) => {
                        signal.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                () = received(terminate) => {},
                () = received(interrupt) => {},
            }
        }
        #[cfg(not(unix))]
        {
            let _ = tokio::signal::ctrl_c().await;
        }
        tracing::info!("shutdown signal received");
    }
}
