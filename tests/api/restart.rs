//! Restart persistence: every job is listed again and unfinished jobs run again to the
//! same result (jobs are deterministic).

use std::time::Duration;

use serde_json::Value;
use trilab::jobs::{Document, JobRecord, JobStatus};

use crate::common::app::{Backing, Store, TestApp};
use crate::common::bodies::two_view_request;

crate::on_each_store!(
    a_job_stopped_mid_run_completes_after_a_restart_with_the_same_result,
    queued_jobs_and_finished_jobs_are_all_listed_after_a_restart,
    a_job_left_running_by_a_killed_process_runs_again,
);

async fn submit(app: &TestApp, body: &Value) -> String {
    let response = app.post_triangulations(body).await;
    assert_eq!(response.status(), 202);
    response.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_owned()
}

async fn a_job_stopped_mid_run_completes_after_a_restart_with_the_same_result(store: Store) {
    let body = two_view_request(150_000);
    let app = TestApp::spawn_with(store, |c| c.workers = 1).await;
    let expected: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let id = submit(&app, &body).await;
    app.wait_for_job(&id, Duration::from_secs(60), |j| j["status"] == "running")
        .await;
    let data = app.stop().await;

    let app = TestApp::spawn_in(data, |c| c.workers = 1).await;
    let job = app.wait_until_finished(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(
        job["attempts"], 2,
        "the job was interrupted and run again: {job}"
    );
    let result: Value = app.get_job_result(&id).await.json().await.unwrap();
    assert_eq!(result, expected);
}

async fn queued_jobs_and_finished_jobs_are_all_listed_after_a_restart(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 1).await;
    let done = submit(&app, &two_view_request(5)).await;
    app.wait_until_finished(&done).await;
    let app_temp = app.stop().await;
    let app = TestApp::spawn_in(app_temp, |c| c.workers = 0).await;
    let waiting = submit(&app, &two_view_request(7)).await;
    let data = app.stop().await;

    let app = TestApp::spawn_in(data, |c| c.workers = 1).await;
    let listed: Value = app.get_jobs("").await.json().await.unwrap();
    assert_eq!(listed["total"], 2);
    let job = app.wait_until_finished(&waiting).await;
    assert_eq!(
        (job["status"].as_str(), job["attempts"].as_u64()),
        (Some("succeeded"), Some(1))
    );
    let result: Value = app.get_job_result(&waiting).await.json().await.unwrap();
    assert_eq!(result["results"][0]["summary"]["points"], 7);
    assert_eq!(
        app.get_job(&done).await.json::<Value>().await.unwrap()["status"],
        "succeeded"
    );
}

async fn a_job_left_running_by_a_killed_process_runs_again(store: Store) {
    // What a SIGKILL leaves behind: the record says `running`, there is no result.
    let backing = Backing::new(store).await;
    let store = backing.open_store().await;
    let mut record = JobRecord::new("triangulation");
    record.status = JobStatus::Running;
    record.attempts = 1;
    let body = two_view_request(10);
    store
        .insert(record.clone(), Document::from_json(&body))
        .await
        .unwrap();
    drop(store);

    let app = TestApp::spawn_in(backing, |_| {}).await;
    let id = record.id.to_string();
    let job = app.wait_until_finished(&id).await;
    assert_eq!(
        (job["status"].as_str(), job["attempts"].as_u64()),
        (Some("succeeded"), Some(2))
    );
    let expected: Value = app.post_triangulate(&body).await.json().await.unwrap();
    assert_eq!(
        app.get_job_result(&id).await.json::<Value>().await.unwrap(),
        expected
    );
}
