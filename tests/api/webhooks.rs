//! Completion notifications: a local receiver gets the job document, signed with the
//! submitter's secret (checked here by an HMAC-SHA256 written from RFC 2104 on SHA-256,
//! not by the server's code), failed attempts are retried with backoff and recorded on the
//! job, the number of attempts is bounded, pending deliveries survive a restart, and a URL
//! the server's `--webhook-allow` does not allow is a 422 at submission.

use std::net::SocketAddr;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::http::{HeaderMap, StatusCode};
use serde_json::{Value, json};
use sha2::{Digest, Sha256};
use tokio::net::TcpListener;
use trilab::api::Config;
use trilab::api::config::WebhookAllow;

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::two_view_request;

crate::on_each_store!(
    a_notification_is_signed_retried_and_recorded_on_the_job,
    attempts_are_bounded_and_each_failure_is_recorded,
    a_pending_notification_is_delivered_after_a_restart,
    a_url_the_server_does_not_allow_is_a_422,
);

/// One request the receiver got.
#[derive(Debug, Clone)]
struct Received {
    headers: HeaderMap,
    body: Vec<u8>,
}

/// A local webhook receiver answering the statuses of `answers` in turn (then 200).
#[derive(Clone)]
struct Receiver {
    address: SocketAddr,
    got: Arc<Mutex<Vec<Received>>>,
}

impl Receiver {
    async fn start(answers: Vec<u16>) -> Self {
        Self::start_on(TcpListener::bind("127.0.0.1:0").await.unwrap(), answers)
    }

    fn start_on(listener: TcpListener, answers: Vec<u16>) -> Self {
        let address = listener.local_addr().unwrap();
        let got = Arc::new(Mutex::new(Vec::new()));
        let seen = Arc::clone(&got);
        let answers = Arc::new(answers);
        let route = axum::routing::post(move |headers: HeaderMap, body: axum::body::Bytes| {
            let seen = Arc::clone(&seen);
            let answers = Arc::clone(&answers);
            async move {
                let mut seen = seen.lock().unwrap();
                let status = answers.get(seen.len()).copied().unwrap_or(200);
                seen.push(Received {
                    headers,
                    body: body.to_vec(),
                });
                StatusCode::from_u16(status).unwrap()
            }
        });
        let router = axum::Router::new().route("/hook", route);
        tokio::spawn(async move { axum::serve(listener, router).await });
        Self { address, got }
    }

    fn url(&self) -> String {
        format!("http://{}/hook", self.address)
    }

    /// Waits until `count` requests arrived; panics after `timeout`.
    async fn wait_for(&self, count: usize, timeout: Duration) -> Vec<Received> {
        let start = std::time::Instant::now();
        loop {
            let got = self.got.lock().unwrap().clone();
            if got.len() >= count {
                return got;
            }
            assert!(
                start.elapsed() < timeout,
                "{} of {count} requests",
                got.len()
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
    }
}

/// HMAC-SHA256 (RFC 2104: H((K ^ opad) || H((K ^ ipad) || m)), 64-byte blocks) in hex.
fn hmac_sha256_hex(key: &[u8], message: &[u8]) -> String {
    let mut block = [0u8; 64];
    if key.len() > 64 {
        block[..32].copy_from_slice(&Sha256::digest(key));
    } else {
        block[..key.len()].copy_from_slice(key);
    }
    let pad = |byte: u8| block.iter().map(|k| k ^ byte).collect::<Vec<u8>>();
    let inner = Sha256::new()
        .chain_update(pad(0x36))
        .chain_update(message)
        .finalize();
    let outer = Sha256::new()
        .chain_update(pad(0x5c))
        .chain_update(inner)
        .finalize();
    outer.iter().map(|b| format!("{b:02x}")).collect()
}

/// Notifications to 127.0.0.1, retried quickly.
fn quick_webhooks(config: &mut Config, attempts: u32) {
    config.webhooks.allow = WebhookAllow {
        entries: vec!["127.0.0.1".parse().unwrap()],
    };
    config.webhooks.attempts = attempts;
    config.webhooks.first_backoff = Duration::from_millis(100);
    config.webhooks.poll = Duration::from_millis(50);
    config.webhooks.timeout = Duration::from_secs(5);
}

fn with_notify(url: &str, secret: Option<&str>) -> Value {
    let mut body = two_view_request(3);
    body["notify"] = match secret {
        Some(secret) => json!({"url": url, "secret": secret}),
        None => json!({"url": url}),
    };
    body
}

async fn submitted(response: reqwest::Response) -> String {
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}

/// Polls the job until its notification is no longer pending.
async fn settled(app: &TestApp, id: &str) -> Value {
    app.wait_for_job(id, Duration::from_secs(60), |job| {
        job["notify"]["state"]
            .as_str()
            .is_some_and(|s| s != "pending")
    })
    .await
}

async fn a_notification_is_signed_retried_and_recorded_on_the_job(store: Store) {
    let receiver = Receiver::start(vec![503]).await;
    let app = TestApp::spawn_with(store, |c| quick_webhooks(c, 5)).await;
    let secret = "a shared secret";
    let id = submitted(
        app.post_triangulations(&with_notify(&receiver.url(), Some(secret)))
            .await,
    )
    .await;
    let got = receiver.wait_for(2, Duration::from_secs(60)).await;
    for request in &got {
        let signature = request.headers["trilab-signature"].to_str().unwrap();
        let expected = format!(
            "sha256={}",
            hmac_sha256_hex(secret.as_bytes(), &request.body)
        );
        assert_eq!(signature, expected);
        assert_eq!(request.headers["content-type"], "application/json");
        assert_eq!(request.headers["trilab-event"], "job.succeeded");
        assert_eq!(request.headers["trilab-job-id"].to_str().unwrap(), id);
        let job: Value = serde_json::from_slice(&request.body).unwrap();
        assert_eq!(job["id"], id.as_str());
        assert_eq!(job["status"], "succeeded");
        assert_eq!(job["links"]["result"], format!("/v1/jobs/{id}/result"));
    }
    // A tampered body does not match its signature.
    let mut tampered = got[1].body.clone();
    tampered[0] ^= 1;
    assert_ne!(
        got[1].headers["trilab-signature"].to_str().unwrap(),
        format!("sha256={}", hmac_sha256_hex(secret.as_bytes(), &tampered))
    );

    let job = settled(&app, &id).await;
    let notify = &job["notify"];
    assert_eq!(notify["state"], "delivered");
    assert_eq!(notify["signed"], true);
    assert_eq!(notify["url"], receiver.url());
    let statuses: Vec<&Value> = notify["attempts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| &a["status"])
        .collect();
    assert_eq!(statuses, [&json!(503), &json!(200)]);
    assert!(notify["next_attempt_at"].is_null());
    // The secret is never shown back.
    let text = app.get_job(&id).await.text().await.unwrap();
    assert!(!text.contains(secret), "{text}");
    // Delivered means delivered: no further request comes.
    tokio::time::sleep(Duration::from_millis(400)).await;
    assert_eq!(receiver.got.lock().unwrap().len(), 2);
}

async fn attempts_are_bounded_and_each_failure_is_recorded(store: Store) {
    // A port nobody listens on: every attempt is refused.
    let closed = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let url = format!("http://{}/hook", closed.local_addr().unwrap());
    drop(closed);
    let app = TestApp::spawn_with(store, |c| quick_webhooks(c, 3)).await;
    let id = submitted(app.post_triangulations(&with_notify(&url, None)).await).await;
    let job = settled(&app, &id).await;
    let notify = &job["notify"];
    assert_eq!(notify["state"], "failed");
    assert_eq!(notify["signed"], false);
    let attempts = notify["attempts"].as_array().unwrap();
    assert_eq!(attempts.len(), 3, "{notify}");
    for attempt in attempts {
        assert!(attempt["status"].is_null());
        assert_eq!(attempt["error"], "could not connect");
    }
    // The waits double: the third attempt came at least 100 + 200 ms after the first.
    let at = |i: usize| {
        time::OffsetDateTime::parse(
            attempts[i]["at"].as_str().unwrap(),
            &time::format_description::well_known::Rfc3339,
        )
        .unwrap()
    };
    assert!(at(2) - at(0) >= time::Duration::milliseconds(300));
}

async fn a_pending_notification_is_delivered_after_a_restart(store: Store) {
    let listener = TcpListener::bind("127.0.0.1:0").await.unwrap();
    let address = listener.local_addr().unwrap();
    drop(listener);
    let url = format!("http://{address}/hook");
    let app = TestApp::spawn_with(store, |c| {
        quick_webhooks(c, 1000);
        c.webhooks.first_backoff = Duration::from_millis(200);
        c.webhooks.max_backoff = Duration::from_millis(200);
    })
    .await;
    let id = submitted(app.post_triangulations(&with_notify(&url, None)).await).await;
    app.wait_for_job(&id, Duration::from_secs(60), |job| {
        job["notify"]["attempts"]
            .as_array()
            .is_some_and(|a| !a.is_empty())
    })
    .await;
    let backing = app.stop().await;

    // The receiver comes up on the URL's port while the server is down.
    let receiver = Receiver::start_on(TcpListener::bind(address).await.unwrap(), vec![]);
    let app = TestApp::spawn_in(backing, |c| {
        quick_webhooks(c, 1000);
        c.webhooks.first_backoff = Duration::from_millis(200);
        c.webhooks.max_backoff = Duration::from_millis(200);
    })
    .await;
    let got = receiver.wait_for(1, Duration::from_secs(60)).await;
    let job: Value = serde_json::from_slice(&got[0].body).unwrap();
    assert_eq!(job["id"], id.as_str());
    let job = settled(&app, &id).await;
    assert_eq!(job["notify"]["state"], "delivered");
    let attempts = job["notify"]["attempts"].as_array().unwrap();
    assert_eq!(attempts.last().unwrap()["status"], 200);
    assert!(attempts.len() >= 2);
}

async fn a_url_the_server_does_not_allow_is_a_422(store: Store) {
    // By default the server posts nowhere.
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let body = with_notify("http://127.0.0.1:9/hook", None);
    let refused = problem(app.post_triangulations(&body).await, 422).await;
    assert_eq!(refused["pointer"], "/notify/url");
    assert!(
        refused["detail"]
            .as_str()
            .unwrap()
            .contains("--webhook-allow is empty"),
        "{refused}"
    );
    let backing = app.stop().await;

    let app = TestApp::spawn_in(backing, |c| {
        c.workers = 0;
        quick_webhooks(c, 3);
    })
    .await;
    for (url, reason) in [
        ("http://10.0.0.1/hook", "not allowed by --webhook-allow"),
        ("http://localhost/hook", "not allowed by --webhook-allow"),
        ("ftp://127.0.0.1/hook", "not http or https"),
        ("not a url", "not a URL"),
    ] {
        let refused = problem(
            app.post_experiments(&json!({
                "preset": "fig3-position", "trials": 2, "notify": {"url": url}
            }))
            .await,
            422,
        )
        .await;
        assert_eq!(refused["pointer"], "/notify/url", "{url}");
        assert!(
            refused["detail"].as_str().unwrap().contains(reason),
            "{url}: {refused}"
        );
    }
    let mut empty_secret = with_notify("http://127.0.0.1:9/hook", Some(""));
    let refused = problem(app.post_triangulations(&empty_secret).await, 422).await;
    assert_eq!(refused["pointer"], "/notify/secret");
    // PostgreSQL's JSONB cannot hold U+0000: both stores refuse it where it is.
    for (field, pointer) in [("secret", "/notify/secret"), ("url", "/notify/url")] {
        let mut nul = with_notify("http://127.0.0.1:9/hook", Some("ok"));
        nul["notify"][field] = json!(format!("{}\u{0}", nul["notify"][field].as_str().unwrap()));
        let refused = problem(app.post_triangulations(&nul).await, 422).await;
        assert_eq!(refused["pointer"], pointer, "{refused}");
    }
    empty_secret["notify"]["secret"] = json!("ok");
    assert_eq!(app.post_triangulations(&empty_secret).await.status(), 202);
    // An unknown field of notify is a 422 like any other.
    let mut unknown = with_notify("http://127.0.0.1:9/hook", None);
    unknown["notify"]["headers"] = json!({});
    problem(app.post_triangulations(&unknown).await, 422).await;
}
