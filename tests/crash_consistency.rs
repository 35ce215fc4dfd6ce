//! `trilab serve` killed with SIGKILL at seeded random moments while a client submits small
//! experiments, lets them run and deletes some; after every kill it is restarted on the same
//! store (a data directory, then a PostgreSQL database when `TRILAB_TEST_DATABASE_URL` is
//! set) and checked:
//! - every job whose 202 the client received exists, unless the client received the 204 of
//!   its deletion (a deletion whose answer was lost may or may not have happened);
//! - every job finishes `succeeded` with the result bytes of a reference run of its spec
//!   (results are deterministic given the spec and its seed: the reference run checks it),
//!   and every figure it names is served;
//! - nothing else appears: a job the client never got a 202 for may exist only when a
//!   submission's answer was lost to the kill, and then it is complete, with the reference
//!   result of one of the specs whose answer was lost;
//! - nothing is half-written: every file of the data directory parses, and once the restarted
//!   server is idle no temporary file or job directory without its record is left; on
//!   PostgreSQL every row has its input and every succeeded job its result.
//!
//! `TRILAB_CRASH_SEED` picks the kill moments and the client's operations (default 1).

#[allow(clippy::collapsible_if)]
mod common;

use std::collections::{HashMap, HashSet};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::{Value, json};

use common::app::{Backing, Store};
use common::postgres;
use common::replica::Replica;

/// Kills per store and run.
const KILLS: usize = 30;
/// Distinct job specs the client submits.
const SPECS: usize = 6;
/// Lease of claimed work on PostgreSQL, seconds (a killed server's jobs run again after it).
const LEASE_SECONDS: &str = "1";
/// Longest time a restarted server may take to finish every job it has.
const SETTLE: Duration = Duration::from_secs(60);

/// A small experiment (tens of milliseconds): 1 to 3 trials per level, seeded.
fn spec(index: usize) -> Value {
    json!({"preset": "fig3-position", "trials": 1 + index % 3, "seed": 4100 + index as u64})
}

fn seed() -> u64 {
    std::env::var("TRILAB_CRASH_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

fn client() -> reqwest::Client {
    reqwest::Client::builder()
        .timeout(Duration::from_secs(20))
        .build()
        .unwrap()
}

fn base(replica: &Replica) -> String {
    replica.app.address.clone()
}

/// What the client knows of the jobs.
#[derive(Debug, Default)]
struct Ledger {
    /// Jobs whose 202 was received (or that appeared for a lost submission), by spec.
    acked: HashMap<String, usize>,
    /// Jobs whose deletion answered 204: never seen again.
    deleted: HashSet<String>,
    /// Specs of submissions whose answer was lost.
    lost_submissions: Vec<usize>,
    /// Jobs whose deletion got no answer: may or may not exist.
    lost_deletes: HashSet<String>,
}

impl Ledger {
    fn live(&self) -> Vec<String> {
        let mut ids: Vec<String> = self
            .acked
            .keys()
            .filter(|id| !self.deleted.contains(*id))
            .cloned()
            .collect();
        ids.sort();
        ids
    }
}

/// Submissions, deletions and reads in a seeded order until a request fails (the kill).
async fn client_ops(address: &str, rng: &mut ChaCha8Rng, ledger: &mut Ledger) {
    let http = client();
    loop {
        let roll = rng.random_range(0..10);
        let live = ledger.live();
        if roll < 5 || live.is_empty() {
            let index = rng.random_range(0..SPECS);
            let sent = http
                .post(format!("{address}/v1/experiments"))
                .json(&spec(index))
                .send()
                .await;
            let answer = match sent {
                Ok(response) => {
                    let status = response.status().as_u16();
                    response.json::<Value>().await.map(|body| (status, body))
                }
                Err(error) => Err(error),
            };
            match answer {
                Ok((202, body)) => {
                    let id = body["id"].as_str().expect("a job id").to_owned();
                    ledger.acked.insert(id, index);
                }
                Ok((429, _)) => tokio::time::sleep(Duration::from_millis(50)).await,
                Ok((status, body)) => panic!("submission answered {status}: {body}"),
                Err(_) => {
                    ledger.lost_submissions.push(index);
                    return;
                }
            }
        } else if roll < 8 {
            let id = live[rng.random_range(0..live.len())].clone();
            match http.delete(format!("{address}/v1/jobs/{id}")).send().await {
                Ok(response) => match response.status().as_u16() {
                    204 => {
                        ledger.deleted.insert(id.clone());
                        ledger.lost_deletes.remove(&id);
                    }
                    409 => {}
                    404 if ledger.lost_deletes.remove(&id) => {
                        ledger.deleted.insert(id);
                    }
                    status => panic!("deleting job {id} answered {status}"),
                },
                Err(_) => {
                    ledger.lost_deletes.insert(id);
                    return;
                }
            }
        } else {
            let id = &live[rng.random_range(0..live.len())];
            match http.get(format!("{address}/v1/jobs/{id}")).send().await {
                Ok(response) => match response.status().as_u16() {
                    200 => {}
                    404 if ledger.lost_deletes.contains(id) => {}
                    status => panic!("job {id} answered {status}"),
                },
                Err(_) => return,
            }
        }
        tokio::time::sleep(Duration::from_millis(rng.random_range(0..15))).await;
    }
}

/// Every job the server lists, once none is queued or running.
async fn settled_jobs(address: &str) -> HashMap<String, Value> {
    let http = client();
    let start = Instant::now();
    loop {
        let mut jobs = HashMap::new();
        let mut offset = 0;
        loop {
            let page: Value = http
                .get(format!("{address}/v1/jobs?limit=500&offset={offset}"))
                .send()
                .await
                .unwrap()
                .json()
                .await
                .unwrap();
            let listed = page["jobs"].as_array().unwrap();
            for job in listed {
                jobs.insert(job["id"].as_str().unwrap().to_owned(), job.clone());
            }
            offset += listed.len();
            if listed.is_empty() || offset >= page["total"].as_u64().unwrap() as usize {
                break;
            }
        }
        if jobs
            .values()
            .all(|j| !matches!(j["status"].as_str(), Some("queued" | "running")))
        {
            return jobs;
        }
        assert!(
            start.elapsed() < SETTLE,
            "jobs still unfinished after {SETTLE:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// The result bytes and the figures of a succeeded job.
async fn outcome(address: &str, id: &str, job: &Value) -> Vec<u8> {
    let http = client();
    assert_eq!(job["status"], "succeeded", "job {id}: {job}");
    let response = http
        .get(format!("{address}/v1/jobs/{id}/result"))
        .send()
        .await
        .unwrap();
    assert_eq!(response.status(), 200, "result of {id}");
    let bytes = response.bytes().await.unwrap().to_vec();
    let names = job["figures"].as_array().unwrap();
    assert!(!names.is_empty(), "job {id} names its figures");
    for name in names {
        let name = name.as_str().unwrap();
        let response = http
            .get(format!("{address}/v1/jobs/{id}/figures/{name}.svg"))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), 200, "figure {name} of {id}");
        let svg = response.text().await.unwrap();
        assert!(svg.trim_end().ends_with("</svg>"), "figure {name} of {id}");
    }
    bytes
}

/// The result of every spec from an undisturbed server, each spec run twice to check that
/// results are deterministic given the spec.
async fn references() -> Vec<Vec<u8>> {
    let backing = Backing::new(Store::File).await;
    let replica = Replica::spawn(&backing, 2);
    let address = base(&replica);
    let http = client();
    let mut ids = Vec::new();
    for index in (0..SPECS).chain(0..SPECS) {
        let response = http
            .post(format!("{address}/v1/experiments"))
            .json(&spec(index))
            .send()
            .await
            .unwrap();
        assert_eq!(response.status(), 202);
        let body: Value = response.json().await.unwrap();
        ids.push(body["id"].as_str().unwrap().to_owned());
    }
    let jobs = settled_jobs(&address).await;
    let mut results = Vec::new();
    for id in &ids {
        results.push(outcome(&address, id, &jobs[id]).await);
    }
    for index in 0..SPECS {
        assert_eq!(
            results[index],
            results[index + SPECS],
            "two runs of spec {index} differ"
        );
        serde_json::from_slice::<Value>(&results[index]).expect("a result is json");
    }
    results.truncate(SPECS);
    results
}

/// Files of a data directory: every one but a temporary file parses; the temporary files
/// and the job directories without a record, by path.
fn scan_data_dir(dir: &Path) -> (usize, Vec<String>) {
    let mut files = 0;
    let mut leftovers = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if path.is_dir() {
                if path.parent().unwrap().file_name() == Some("jobs".as_ref())
                    && !path.join("job.json").exists()
                {
                    leftovers.push(path.display().to_string());
                }
                stack.push(path);
                continue;
            }
            if name.starts_with('.') {
                leftovers.push(path.display().to_string());
                continue;
            }
            let bytes = std::fs::read(&path).unwrap();
            files += 1;
            if name.ends_with(".json") {
                if let Err(error) = serde_json::from_slice::<Value>(&bytes) {
                    panic!("{} does not parse: {error}", path.display());
                }
            } else if name.ends_with(".svg") {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.trim_end().ends_with("</svg>"), "{}", path.display());
            }
        }
    }
    (files, leftovers)
}

/// A job row's status, input document and media type, and result document.
type JobRow = (String, Option<Vec<u8>>, Option<String>, Option<Vec<u8>>);

/// Rows of the jobs table: inputs and results present and readable.
async fn scan_database(url: &str) -> usize {
    use sqlx::Connection;
    let mut conn = sqlx::PgConnection::connect(url).await.unwrap();
    let rows: Vec<JobRow> =
        sqlx::query_as("SELECT status, input_document, input_type, result_document FROM jobs")
            .fetch_all(&mut conn)
            .await
            .unwrap();
    for (status, input, input_type, result) in &rows {
        let input = input.as_ref().expect("a job row without its input");
        assert_eq!(input_type.as_deref(), Some("application/json"));
        serde_json::from_slice::<Value>(input).expect("a stored input parses");
        if status == "succeeded" {
            let result = result.as_ref().expect("a succeeded job row has its result");
            serde_json::from_slice::<Value>(result).expect("a stored result parses");
        }
    }
    rows.len()
}

/// Figures of one store's run.
#[derive(Debug, Default)]
struct Figures {
    kills: usize,
    jobs_checked: usize,
    acknowledged: usize,
    lost_submissions: usize,
    lost_submissions_stored: usize,
    deleted: usize,
    files_scanned: usize,
    rows_scanned: usize,
    leftovers_after_kill: usize,
}

async fn run(backing: Arc<Backing>, label: &str) {
    let references = references().await;
    let mut rng = ChaCha8Rng::seed_from_u64(seed());
    let mut ledger = Ledger::default();
    let mut figures = Figures::default();
    let mut replica = Replica::spawn_with_lease(&backing, 2, LEASE_SECONDS);
    let started = Instant::now();
    for round in 0..KILLS {
        let address = base(&replica);
        let delay = Duration::from_millis(rng.random_range(20..400));
        let pid = replica.pid().to_string();
        let killer = std::thread::spawn(move || {
            std::thread::sleep(delay);
            assert!(
                Command::new("kill")
                    .args(["-KILL", &pid])
                    .status()
                    .unwrap()
                    .success()
            );
        });
        let lost_before = ledger.lost_submissions.len();
        client_ops(&address, &mut rng, &mut ledger).await;
        killer.join().unwrap();
        drop(replica);
        figures.kills += 1;
        figures.lost_submissions += ledger.lost_submissions.len() - lost_before;

        if backing.database_url.is_none() {
            let (files, leftovers) = scan_data_dir(backing.temp.path());
            figures.files_scanned += files;
            figures.leftovers_after_kill += leftovers.len();
        }

        replica = Replica::spawn_with_lease(&backing, 2, LEASE_SECONDS);
        let address = base(&replica);
        let jobs = settled_jobs(&address).await;
        for id in ledger.acked.keys().cloned().collect::<Vec<_>>() {
            if ledger.deleted.contains(&id) {
                assert!(
                    !jobs.contains_key(&id),
                    "round {round}: deleted job {id} is back"
                );
            } else if ledger.lost_deletes.remove(&id) {
                if !jobs.contains_key(&id) {
                    ledger.deleted.insert(id);
                }
            } else {
                assert!(
                    jobs.contains_key(&id),
                    "round {round}: acknowledged job {id} is gone"
                );
            }
        }
        for (id, job) in &jobs {
            let bytes = outcome(&address, id, job).await;
            match ledger.acked.get(id) {
                Some(&index) => assert!(
                    bytes == references[index],
                    "round {round}: job {id} (spec {index}) has another result than the reference"
                ),
                None => {
                    let position = ledger
                        .lost_submissions
                        .iter()
                        .position(|&index| references[index] == bytes)
                        .unwrap_or_else(|| {
                            panic!(
                                "round {round}: job {id} appeared without a lost submission \
                                 of its spec: {job}"
                            )
                        });
                    let index = ledger.lost_submissions.remove(position);
                    ledger.acked.insert(id.clone(), index);
                    figures.lost_submissions_stored += 1;
                }
            }
            figures.jobs_checked += 1;
        }
        match &backing.database_url {
            Some(url) => {
                let rows = scan_database(url).await;
                figures.rows_scanned += rows;
                assert_eq!(rows, jobs.len(), "round {round}: rows and listed jobs");
            }
            None => {
                let (files, leftovers) = scan_data_dir(backing.temp.path());
                figures.files_scanned += files;
                assert!(
                    leftovers.is_empty(),
                    "round {round}: left after a restart: {leftovers:?}"
                );
            }
        }
    }
    drop(replica);
    figures.acknowledged = ledger.acked.len();
    figures.deleted = ledger.deleted.len();
    let scanned = match &backing.database_url {
        Some(_) => format!("{} rows read", figures.rows_scanned),
        None => format!(
            "{} files parsed, {} temporary files or record-less job directories found right \
             after a kill and gone after the restart",
            figures.files_scanned, figures.leftovers_after_kill
        ),
    };
    println!(
        "crash consistency on the {label} store (seed {}): {} kills survived, {} job checks \
         ({} jobs acknowledged, {} deleted with 204; {} submissions lost to a kill, {} of them \
         stored), {scanned}, {:.1} s",
        seed(),
        figures.kills,
        figures.jobs_checked,
        figures.acknowledged,
        figures.deleted,
        figures.lost_submissions,
        figures.lost_submissions_stored,
        started.elapsed().as_secs_f64()
    );
    assert!(figures.kills >= KILLS);
}

#[tokio::test(flavor = "multi_thread")]
async fn sigkill_loses_no_acknowledged_job_on_the_file_store() {
    run(Backing::new(Store::File).await, "file").await;
}

#[tokio::test(flavor = "multi_thread")]
async fn sigkill_loses_no_acknowledged_job_on_postgres() {
    if postgres::server_url().is_none() {
        return;
    }
    run(Backing::new(Store::Postgres).await, "postgresql").await;
}
