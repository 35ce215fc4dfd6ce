//! The deliverer: a background task that posts the job document of every ended job with a
//! pending notification, retrying with exponential backoff up to a bounded number of
//! attempts, every attempt recorded on the job.
//!
//! Pending notifications live in the job store, so a restart (or, on a shared database,
//! another replica) picks them up; the store's claim keeps two deliverers from trying the
//! same one at once. Delivery is at least once: a receiver should treat a repeated job id
//! and status as one event.

use std::sync::Arc;
use std::time::Duration;

use reqwest::Url;
use reqwest::header::{CONTENT_TYPE, HeaderValue, USER_AGENT};
use time::OffsetDateTime;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;
use tracing::Instrument;

use super::allow::WebhookAllow;
use super::signature::{SIGNATURE_HEADER, sign};
use crate::jobs::{DeliveryAttempt, DeliveryState, JobRecord, JobStore, Notification};

/// How notifications are delivered.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WebhookOptions {
    pub allow: WebhookAllow,
    /// Attempts in all, the first included (at least 1).
    pub attempts: u32,
    /// How long one attempt may take, connection included.
    pub timeout: Duration,
    /// The wait after the first failed attempt; each further wait doubles, up to
    /// [`WebhookOptions::max_backoff`].
    pub first_backoff: Duration,
    pub max_backoff: Duration,
    /// How often the store is asked for due notifications.
    pub poll: Duration,
}

impl Default for WebhookOptions {
    fn default() -> Self {
        Self {
            allow: WebhookAllow::default(),
            attempts: 8,
            timeout: Duration::from_secs(10),
            first_backoff: Duration::from_secs(2),
            max_backoff: Duration::from_secs(600),
            poll: Duration::from_secs(1),
        }
    }
}

/// The wait before attempt `failed + 1` after `failed` failed attempts (`failed >= 1`).
pub fn backoff(options: &WebhookOptions, failed: u32) -> Duration {
    let doublings = failed.saturating_sub(1).min(30);
    options
        .first_backoff
        .saturating_mul(1 << doublings)
        .min(options.max_backoff)
}

/// The body of a job's notification: the job document.
pub type RenderJob = Arc<dyn Fn(&JobRecord) -> serde_json::Result<Vec<u8>> + Send + Sync>;

/// Notifications claimed per poll.
const BATCH: usize = 32;

/// The running deliverer.
#[derive(Debug)]
pub struct Deliverer {
    stop: oneshot::Sender<()>,
    handle: JoinHandle<()>,
}

impl Deliverer {
    /// Delivers the due notifications of `store` every [`WebhookOptions::poll`] until
    /// [`Deliverer::stop`].
    pub fn start(store: Arc<dyn JobStore>, options: WebhookOptions, render: RenderJob) -> Self {
        let (stop, mut stopped) = oneshot::channel::<()>();
        let handle = tokio::spawn(async move {
            let client = match client(&options) {
                Ok(client) => client,
                Err(error) => {
                    tracing::error!(%error, "no webhook client: notifications stay pending");
                    return;
                }
            };
            let mut interval = tokio::time::interval(options.poll);
            interval.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
            loop {
                tokio::select! {
                    _ = interval.tick() => {}
                    _ = &mut stopped => return,
                }
                // An attempt's lease outlasts its timeout, so no other deliverer takes it.
                let lease = options.timeout + Duration::from_secs(5);
                let due = store
                    .claim_due_notifications(OffsetDateTime::now_utc(), lease, BATCH)
                    .await;
                match due {
                    Ok(records) => {
                        let deliveries = records.into_iter().map(|record| {
                            // The job's span, as on the worker: its id and its request's.
                            let span = tracing::info_span!("job", id = %record.id,
                                    request_id = record.request_id.as_deref());
                            deliver(&*store, &client, &options, &render, record).instrument(span)
                        });
                        futures::future::join_all(deliveries).await;
                    }
                    Err(error) => tracing::warn!(%error, "reading due notifications"),
                }
            }
        });
        Self { stop, handle }
    }

    /// Stops delivering and waits for the attempts under way.
    pub async fn stop(self) {
        let _ = self.stop.send(());
        let _ = self.handle.await;
    }
}

fn client(options: &WebhookOptions) -> reqwest::Result<reqwest::Client> {
    reqwest::Client::builder()
        .timeout(options.timeout)
        .connect_timeout(options.timeout)
        // A redirect could lead anywhere: the allowed URL answers for itself.
        .redirect(reqwest::redirect::Policy::none())
        .no_proxy()
        .build()
}

/// One attempt for `record`, its outcome stored on the job.
async fn deliver(
    store: &dyn JobStore,
    client: &reqwest::Client,
    options: &WebhookOptions,
    render: &RenderJob,
    record: JobRecord,
) {
    let Some(mut notify) = record.notify.clone() else {
        return;
    };
    let attempt = attempt(client, options, render, &record, &notify).await;
    let delivered = attempt.status.is_some_and(|s| (200..300).contains(&s));
    let tried = u32::try_from(notify.attempts.len() + 1).unwrap_or(u32::MAX);
    match (&attempt.status, &attempt.error) {
        (_, Some(error)) => {
            tracing::warn!(job = %record.id, attempt = tried, %error, "notification not delivered")
        }
        (Some(status), None) if !delivered => {
            tracing::warn!(job = %record.id, attempt = tried, status, "notification refused")
        }
        _ => tracing::info!(job = %record.id, attempt = tried, "notification delivered"),
    }
    notify.attempts.push(attempt);
    let allowed = Url::parse(&notify.url)
        .map_err(|e| e.to_string())
        .and_then(|url| options.allow.check(&url))
        .is_ok();
    (notify.state, notify.next_attempt_at) = if delivered {
        (DeliveryState::Delivered, None)
    } else if tried >= options.attempts || !allowed {
        (DeliveryState::Failed, None)
    } else {
        let wait = backoff(options, tried);
        (
            DeliveryState::Pending,
            Some(OffsetDateTime::now_utc() + wait),
        )
    };
    if let Err(error) = store.set_notification(record.id, notify).await {
        tracing::warn!(job = %record.id, %error, "storing a notification's attempt");
    }
}

/// Posts the job document once; the status, or why there is none.
async fn attempt(
    client: &reqwest::Client,
    options: &WebhookOptions,
    render: &RenderJob,
    record: &JobRecord,
    notify: &Notification,
) -> DeliveryAttempt {
    let at = OffsetDateTime::now_utc();
    let failed = |error: String| DeliveryAttempt {
        at,
        status: None,
        error: Some(error),
    };
    let url = match Url::parse(&notify.url) {
        Ok(url) => url,
        Err(error) => return failed(format!("not a URL: {error}")),
    };
    if let Err(reason) = options.allow.check(&url) {
        return failed(reason);
    }
    let body = match render(record) {
        Ok(body) => body,
        Err(error) => return failed(format!("serialising the job: {error}")),
    };
    let mut request = client
        .post(url)
        .header(CONTENT_TYPE, HeaderValue::from_static("application/json"))
        .header(USER_AGENT, concat!("trilab/", env!("CARGO_PKG_VERSION")))
        .header("trilab-event", format!("job.{}", record.status))
        .header("trilab-job-id", record.id.to_string());
    if let Some(secret) = &notify.secret {
        request = request.header(SIGNATURE_HEADER, sign(secret, &body));
    }
    match request.body(body).send().await {
        Ok(response) => DeliveryAttempt {
            at,
            status: Some(response.status().as_u16()),
            error: None,
        },
        Err(error) => failed(describe(&error)),
    }
}

/// A short reason for a failed request.
fn describe(error: &reqwest::Error) -> String {
    if error.is_timeout() {
        "timed out".to_owned()
    } else if error.is_connect() {
        "could not connect".to_owned()
    } else {
        let mut text = error.to_string();
        let mut source = std::error::Error::source(error);
        while let Some(inner) = source {
            text = format!("{text}: {inner}");
            source = inner.source();
        }
        text
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_backoff_doubles_from_the_first_wait_up_to_the_cap() {
        let options = WebhookOptions {
            first_backoff: Duration::from_secs(2),
            max_backoff: Duration::from_secs(20),
            ..WebhookOptions::default()
        };
        let waits: Vec<u64> = (1..=6).map(|n| backoff(&options, n).as_secs()).collect();
        assert_eq!(waits, [2, 4, 8, 16, 20, 20]);
        assert_eq!(backoff(&options, 1000), Duration::from_secs(20));
    }
}
