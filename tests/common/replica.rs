//! A `trilab serve` process on a test database, and the single-process reference result.

use std::io::{BufRead, BufReader, Write};
use std::process::{Child, Command, Stdio};
use std::sync::Arc;

use serde_json::Value;

use super::app::{Backing, Store, TestApp};
use super::postgres;

const BINARY: &str = env!("CARGO_BIN_EXE_trilab");

/// Lease of the test replicas: a killed replica's shards are claimed again after this.
pub const LEASE_SECONDS: &str = "2";

/// A sweep of 3 configurations x 10 levels x `trials` trials, in shards of
/// `UNITS_PER_SHARD.0` trials (5000: `sweep(1000)` has 6 shards).
pub fn sweep(trials: usize) -> Value {
    serde_json::json!({"preset": "fig3-position", "trials": trials, "seed": 20261215})
}

/// A replica process; killed (SIGKILL) when dropped.
pub struct Replica {
    child: Child,
    pub app: TestApp,
}

impl Replica {
    /// `trilab serve` on `backing` with `workers` workers.
    pub fn spawn(backing: &Arc<Backing>, workers: usize) -> Self {
        Self::spawn_with_lease(backing, workers, LEASE_SECONDS)
    }

    /// `trilab serve` on `backing` with `workers` workers and a lease of `lease_seconds`.
    pub fn spawn_with_lease(backing: &Arc<Backing>, workers: usize, lease_seconds: &str) -> Self {
        let mut child = Command::new(BINARY)
            .args([
                "serve",
                "--bind",
                "127.0.0.1:0",
                "--lease-seconds",
                lease_seconds,
            ])
            .args(["--workers", &workers.to_string()])
            .args(backing.serve_args())
            .env("RUST_LOG", "info")
            .env("NO_COLOR", "1")
            .stdout(Stdio::piped())
            .spawn()
            .expect("trilab serve starts");
        let mut stdout = BufReader::new(child.stdout.take().unwrap());
        let mut address = None;
        let mut line = String::new();
        while stdout.read_line(&mut line).unwrap_or(0) > 0 {
            if let Some(at) = line.find("address=") {
                let rest = &line[at + "address=".len()..];
                address = Some(rest.split_whitespace().next().unwrap().to_owned());
                break;
            }
            line.clear();
        }
        let address = address.expect("the replica logs its address");
        // Keep draining the log (a full pipe would block the replica); show it on failure.
        let pid = child.id();
        std::thread::spawn(move || {
            for line in stdout.lines().map_while(Result::ok) {
                let _ = writeln!(std::io::stderr(), "[replica {pid}] {line}");
            }
        });
        Self {
            child,
            app: TestApp::attach(format!("http://{address}"), Arc::clone(backing)),
        }
    }

    /// The process id (for a SIGKILL sent from another thread).
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// SIGKILL: no shutdown, no lease given back.
    pub fn kill(mut self) {
        self.child.kill().expect("kill -9");
        self.child.wait().unwrap();
    }
}

impl Drop for Replica {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Submits an experiment; its id.
pub async fn submit(app: &TestApp, body: &Value) -> String {
    let response = app.post_experiments(body).await;
    assert_eq!(response.status(), 202, "{:?}", response.text().await);
    response.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned()
}

/// The stored result bytes of a succeeded job.
pub async fn result_bytes(app: &TestApp, id: &str) -> Vec<u8> {
    let response = app.get_job_result(id).await;
    assert_eq!(response.status(), 200);
    response.bytes().await.unwrap().to_vec()
}

/// The result of `body` run by one process on the file store.
pub async fn single_process_result(body: &Value) -> Vec<u8> {
    let app = TestApp::spawn_in(Backing::new(Store::File).await, |_| {}).await;
    let id = submit(&app, body).await;
    // One worker runs every shard and the paired statistics: minutes for the largest sweep
    // on a loaded debug build.
    let job = app
        .wait_for_job(&id, std::time::Duration::from_secs(600), |job| {
            matches!(
                job["status"].as_str(),
                Some("succeeded" | "failed" | "cancelled")
            )
        })
        .await;
    assert_eq!(job["status"], "succeeded", "{job}");
    result_bytes(&app, &id).await
}

/// A fresh database on the test server as a [`Backing`]; `None` when opted out.
pub async fn database() -> Option<Arc<Backing>> {
    let url = postgres::fresh_database().await?;
    Some(Arc::new(Backing {
        temp: tempfile::tempdir().unwrap(),
        database_url: Some(url),
    }))
}
