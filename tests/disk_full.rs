//! `trilab serve` with its data directory on a 4 MiB tmpfs that the test fills: submissions
//! and dataset uploads that cannot be stored get a 507 problem with `Retry-After`, a running
//! job that cannot write its result fails with the reason on its record, a job whose failure
//! cannot be written either stays unfinished and completes once space returns, `/ready` is
//! 503 while the store is full, nothing stored earlier changes, and the service recovers
//! when space is freed.
//!
//! Mounting needs root: the test says so and returns when not root (CI runs as root), and
//! fails when the mount fails as root.

#[allow(clippy::collapsible_if)]
mod common;

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use serde_json::{Value, json};

use common::app::{Backing, TestApp, problem};
use common::replica::{Replica, result_bytes, submit};

/// Size of the tmpfs.
const TMPFS_SIZE: &str = "4m";
/// Free space left while a job runs: room for its records, not for its result.
const HEADROOM: u64 = 8 * 1024;

fn is_root() -> bool {
    let output = Command::new("id").arg("-u").output().unwrap();
    String::from_utf8_lossy(&output.stdout).trim() == "0"
}

/// The tmpfs mounted on a temporary directory; unmounted when dropped.
struct Tmpfs {
    dir: PathBuf,
}

impl Tmpfs {
    fn mount(dir: &Path) -> Self {
        let output = Command::new("mount")
            .args(["-t", "tmpfs", "-o", &format!("size={TMPFS_SIZE}"), "tmpfs"])
            .arg(dir)
            .output()
            .expect("mount runs");
        assert!(
            output.status.success(),
            "mounting a tmpfs as root failed: {}",
            String::from_utf8_lossy(&output.stderr)
        );
        Self {
            dir: dir.to_path_buf(),
        }
    }

    /// Bytes free for unprivileged writes.
    fn available(&self) -> u64 {
        let output = Command::new("stat")
            .args(["-f", "-c", "%a %S"])
            .arg(&self.dir)
            .output()
            .unwrap();
        let text = String::from_utf8(output.stdout).unwrap();
        let mut fields = text.split_whitespace().map(|f| f.parse::<u64>().unwrap());
        fields.next().unwrap() * fields.next().unwrap()
    }

    /// Writes `name` (outside the store's directories) until `leave` bytes are free or the
    /// device is full.
    fn fill(&self, name: &str, leave: u64) {
        let mut file = std::fs::File::create(self.dir.join(name)).unwrap();
        let chunk = [0u8; 4096];
        while self.available() > leave {
            if file.write_all(&chunk).is_err() {
                break;
            }
            let _ = file.flush();
        }
    }

    fn free(&self, name: &str) {
        std::fs::remove_file(self.dir.join(name)).unwrap();
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg("-l").arg(&self.dir).status();
    }
}

fn sweep(trials: usize, seed: u64) -> Value {
    json!({"preset": "fig3-position", "trials": trials, "seed": seed})
}

fn toy_upload(id: &str) -> Value {
    let view = |i: usize| {
        json!({"name": format!("v{i}"), "intrinsics": {"fx": 100, "fy": 100, "cx": 50, "cy": 40},
               "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
               "translation": [-(i as f64), 0, 0], "center": [i as f64, 0, 0]})
    };
    json!({
        "dataset": {
            "format": "trilab-dataset/1", "id": id, "name": "Toy", "description": "a rig",
            "citation": "none",
            "provenance": {"source": "made up", "detector": "none", "matching": "none",
                           "verification": "none", "tracks": "none",
                           "reference_points": "exact", "built_by": "test", "report": {}},
            "image_size": [100, 80],
            "views": (0..2).map(view).collect::<Vec<_>>()},
        "tracks": {"format": "trilab-dataset/1", "dataset": id,
                   "tracks": [{"point": [0.5, 0, 10], "observations": [[0, 55, 40], [1, 45, 40]]}]}
    })
}

async fn assert_insufficient_storage(response: reqwest::Response, what: &str) {
    let retry_after = response
        .headers()
        .get("retry-after")
        .map(|v| v.to_str().unwrap().to_owned());
    let body = problem(response, 507).await;
    assert_eq!(body["type"], "/problems/insufficient-storage", "{body}");
    assert_eq!(
        body["detail"],
        format!("{what} could not be stored: the job store is full, retry in 10 s")
    );
    assert_eq!(retry_after.as_deref(), Some("10"));
}

async fn wait_ready(app: &TestApp, status: u16, timeout: Duration) -> (Duration, Value) {
    let start = Instant::now();
    loop {
        let response = app.get_ready().await;
        if response.status() == status {
            let body = response.json().await.unwrap_or(Value::Null);
            return (start.elapsed(), body);
        }
        assert!(start.elapsed() < timeout, "/ready never became {status}");
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// Every file of the store parses and no temporary file is left.
fn scan(dir: &Path) -> usize {
    let mut files = 0;
    let mut stack = vec![dir.join("jobs"), dir.join("datasets")];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            assert!(!name.starts_with('.'), "left behind: {}", path.display());
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            let bytes = std::fs::read(&path).unwrap();
            if name.ends_with(".json") {
                serde_json::from_slice::<Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            }
            files += 1;
        }
    }
    files
}

/// Stores a job of `body` with a server that runs nothing, so that the next server runs it.
async fn stored_unrun(backing: &Arc<Backing>, body: &Value) -> String {
    let replica = Replica::spawn(backing, 0);
    let id = submit(&replica.app, body).await;
    drop(replica);
    id
}

#[tokio::test(flavor = "multi_thread")]
async fn a_full_data_directory_is_507_and_503_and_loses_nothing() {
    if !is_root() {
        eprintln!("skipping the disk-full test: mounting a tmpfs needs root");
        return;
    }
    let backing = Arc::new(Backing {
        temp: tempfile::tempdir().unwrap(),
        database_url: None,
    });
    let tmpfs = Tmpfs::mount(backing.temp.path());

    // Stored before the disk fills: three jobs and a dataset.
    let replica = Replica::spawn(&backing, 1);
    let mut before = Vec::new();
    for seed in 1..=3 {
        let id = submit(&replica.app, &sweep(2, seed)).await;
        assert_eq!(
            replica.app.wait_until_finished(&id).await["status"],
            "succeeded"
        );
        before.push((id.clone(), result_bytes(&replica.app, &id).await));
    }
    assert_eq!(
        replica.app.post_dataset(&toy_upload("kept")).await.status(),
        201
    );
    drop(replica);

    // A job run while only HEADROOM is left: its result does not fit, its failure does.
    let failed = stored_unrun(&backing, &sweep(3, 11)).await;
    tmpfs.fill("filler-1", HEADROOM);
    let replica = Replica::spawn(&backing, 1);
    let job = replica.app.wait_until_finished(&failed).await;
    assert_eq!(job["status"], "failed", "{job}");
    assert_eq!(
        job["error"],
        "the result could not be stored: the job store is full"
    );
    drop(replica);
    tmpfs.free("filler-1");

    // A job run on a full device: neither its start, its result nor its failure can be
    // written, so it stays unfinished; the server starts all the same.
    let stuck = stored_unrun(&backing, &sweep(3, 12)).await;
    tmpfs.fill("filler-2", 0);
    let replica = Replica::spawn(&backing, 1);
    let app = &replica.app;
    let (_, ready) = wait_ready(app, 503, Duration::from_secs(10)).await;
    assert_eq!(
        ready["detail"],
        "job store is full: no room for a 64 KiB write"
    );
    assert_eq!(app.get_health().await.status(), 200);
    assert_insufficient_storage(app.post_experiments(&sweep(2, 4)).await, "the job").await;
    assert_insufficient_storage(
        app.post_dataset(&toy_upload("refused")).await,
        "the dataset",
    )
    .await;
    tokio::time::sleep(Duration::from_secs(2)).await;
    let job: Value = app.get_job(&stuck).await.json().await.unwrap();
    assert!(
        matches!(job["status"].as_str(), Some("running" | "queued")),
        "a job whose outcome could not be written stays unfinished: {job}"
    );
    for (id, bytes) in &before {
        assert_eq!(&result_bytes(app, id).await, bytes, "job {id} while full");
    }

    // Space returns.
    tmpfs.free("filler-2");
    let (recovery, _) = wait_ready(app, 200, Duration::from_secs(10)).await;
    let after = submit(app, &sweep(2, 4)).await;
    assert_eq!(app.wait_until_finished(&after).await["status"], "succeeded");
    assert_eq!(app.post_dataset(&toy_upload("later")).await.status(), 201);
    let completed = Instant::now();
    let job = app
        .wait_for_job(&stuck, Duration::from_secs(60), |j| {
            j["status"] == "succeeded" || j["status"] == "failed"
        })
        .await;
    let completed = completed.elapsed() + recovery;
    assert_eq!(job["status"], "succeeded", "{job}");
    let again = submit(app, &sweep(3, 12)).await;
    assert_eq!(app.wait_until_finished(&again).await["status"], "succeeded");
    assert_eq!(
        result_bytes(app, &stuck).await,
        result_bytes(app, &again).await,
        "the job run after space returned has the result of an undisturbed run"
    );
    for (id, bytes) in &before {
        assert_eq!(
            &result_bytes(app, id).await,
            bytes,
            "job {id} after recovery"
        );
    }
    let job: Value = app.get_job(&failed).await.json().await.unwrap();
    assert_eq!(job["status"], "failed");
    for id in ["kept", "later"] {
        assert_eq!(app.get_dataset(id).await.status(), 200, "dataset {id}");
    }
    assert_eq!(app.get_dataset("refused").await.status(), 404);
    drop(replica);

    // A restart reads everything back.
    let files = scan(backing.temp.path());
    let replica = Replica::spawn(&backing, 1);
    for (id, bytes) in &before {
        assert_eq!(
            &result_bytes(&replica.app, id).await,
            bytes,
            "job {id} after a restart"
        );
    }
    assert_eq!(replica.app.get_dataset("kept").await.status(), 200);
    println!(
        "disk full on a {TMPFS_SIZE} tmpfs: 507 for a job and a dataset, 503 from /ready, \
         /ready 200 {:.2} s after space returned, the job cut by the full device succeeded \
         {:.1} s after, {} files parsed",
        recovery.as_secs_f64(),
        completed.as_secs_f64(),
        files
    );
    drop(replica);
    drop(tmpfs);
}
