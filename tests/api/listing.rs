//! A job's name and labels, the label filter and keyset paging of `GET /v1/jobs`, and the
//! progress document (fraction, stage, estimated finish). `workers = 0` keeps jobs queued.

use std::collections::HashSet;
use std::time::Duration;

use serde_json::{Value, json};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::two_view_request;

crate::on_each_store!(
    names_and_labels_are_kept_and_filter_the_listing,
    keyset_pages_cover_the_listing_once_while_jobs_arrive,
    bad_labels_tokens_and_job_fields_on_a_synchronous_request_are_refused,
    a_running_job_reports_fraction_stage_and_expected_finish,
);

fn labelled(team: &str, run: usize) -> Value {
    let mut body = two_view_request(2);
    body["name"] = json!(format!("{team} run {run}"));
    body["labels"] = json!({"team": team, "run": run.to_string()});
    body
}

async fn submit(app: &TestApp, body: &Value) -> String {
    let response = app.post_triangulations(body).await;
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}

async fn ids(app: &TestApp, query: &str) -> (Vec<String>, Value) {
    let response = app.get_jobs(query).await;
    assert_eq!(response.status(), 200, "{query}");
    let page: Value = response.json().await.unwrap();
    let ids = page["jobs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|job| job["id"].as_str().unwrap().to_owned())
        .collect();
    (ids, page)
}

async fn names_and_labels_are_kept_and_filter_the_listing(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let mut vision = Vec::new();
    for run in 0..3 {
        vision.push(submit(&app, &labelled("vision", run)).await);
    }
    let other = submit(&app, &labelled("mapping", 0)).await;
    let plain = submit(&app, &two_view_request(2)).await;

    let job: Value = app.get_job(&vision[1]).await.json().await.unwrap();
    assert_eq!(job["name"], "vision run 1");
    assert_eq!(job["labels"], json!({"team": "vision", "run": "1"}));
    let job: Value = app.get_job(&plain).await.json().await.unwrap();
    assert!(job["name"].is_null());
    assert_eq!(job["labels"], json!({}));
    // The labels are the job's, not its input's.
    let input: Value = app.get_job_input(&vision[0]).await.json().await.unwrap();
    assert!(input.get("labels").is_none() && input.get("name").is_none());

    let (found, page) = ids(&app, "label=team=vision").await;
    let mut expected = vision.clone();
    expected.reverse();
    assert_eq!(found, expected);
    assert_eq!(page["total"], 3);
    let (found, _) = ids(&app, "label=team=vision,run=2").await;
    assert_eq!(found, [vision[2].clone()]);
    let (found, _) = ids(&app, "label=team=mapping&kind=triangulation").await;
    assert_eq!(found, [other]);
    let (found, page) = ids(&app, "label=team=nobody").await;
    assert!(found.is_empty());
    assert_eq!(page["total"], 0);

    // A rerun keeps the name and the labels.
    let rerun = app.post_job_rerun(&vision[0], None).await;
    assert_eq!(rerun.status(), 202);
    let rerun: Value = rerun.json().await.unwrap();
    assert_eq!(rerun["name"], "vision run 0");
    assert_eq!(rerun["labels"]["run"], "0");
    let (found, _) = ids(&app, "label=run=0,team=vision").await;
    assert_eq!(found.len(), 2);
}

async fn keyset_pages_cover_the_listing_once_while_jobs_arrive(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let mut submitted = Vec::new();
    for _ in 0..7 {
        submitted.push(submit(&app, &two_view_request(2)).await);
    }
    let (first, page) = ids(&app, "limit=3").await;
    assert_eq!(first.len(), 3);
    let mut seen: Vec<String> = first;
    let mut token = page["next_page_token"].as_str().unwrap().to_owned();
    // A job submitted between pages comes before the first page: the pages after it are
    // unchanged (offset paging would show a job twice).
    let newer = submit(&app, &two_view_request(2)).await;
    loop {
        let (more, page) = ids(&app, &format!("limit=3&page_token={token}")).await;
        assert_eq!(page["total"], 8);
        seen.extend(more);
        match page["next_page_token"].as_str() {
            Some(next) => token = next.to_owned(),
            None => break,
        }
    }
    let unique: HashSet<&String> = seen.iter().collect();
    assert_eq!(unique.len(), seen.len(), "no job twice");
    submitted.reverse();
    assert_eq!(seen, submitted);
    assert!(!seen.contains(&newer));
    // The last page has no token; one exactly full page says so too.
    let (all, page) = ids(&app, "limit=8").await;
    assert_eq!(all.len(), 8);
    assert!(page["next_page_token"].is_null());
}

async fn bad_labels_tokens_and_job_fields_on_a_synchronous_request_are_refused(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    for query in [
        "label=team",
        "label=Team=vision",
        "label=team=a%20b",
        "page_token=nonsense",
        "page_token=1.00000000000000000000000000000000&offset=1",
    ] {
        problem(app.get_jobs(query).await, 400).await;
    }
    for (field, value, pointer) in [
        ("labels", json!({"Team": "x"}), "/labels/Team"),
        ("labels", json!({"team": "a b"}), "/labels/team"),
        ("name", json!(""), "/name"),
        ("name", json!("x".repeat(201)), "/name"),
        ("name", json!("a\nb"), "/name"),
    ] {
        let mut body = two_view_request(2);
        body[field] = value;
        let refused = problem(app.post_triangulations(&body).await, 422).await;
        assert_eq!(refused["pointer"], pointer, "{body}");
    }
    let mut body = two_view_request(2);
    body["name"] = json!("sync");
    let refused = problem(app.post_triangulate(&body).await, 422).await;
    assert_eq!(refused["pointer"], "/name");
    assert!(
        refused["detail"]
            .as_str()
            .unwrap()
            .contains("/v1/triangulations")
    );
}

async fn a_running_job_reports_fraction_stage_and_expected_finish(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 1).await;
    let response = app
        .post_experiments(&json!({"preset": "fig3-position", "trials": 20000, "seed": 1}))
        .await;
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    let id = job["id"].as_str().unwrap().to_owned();
    assert!(job["progress"]["fraction"].is_null() || job["progress"]["total"] != 0);
    let running = app
        .wait_for_job(&id, Duration::from_secs(120), |job| {
            job["status"] == "running" && job["progress"]["done"].as_u64() > Some(0)
        })
        .await;
    let progress = &running["progress"];
    let (done, total) = (
        progress["done"].as_f64().unwrap(),
        progress["total"].as_f64().unwrap(),
    );
    assert_eq!(progress["fraction"].as_f64().unwrap(), done / total);
    assert_eq!(progress["stage"], "simulating");
    let parse = |text: &Value| {
        time::OffsetDateTime::parse(
            text.as_str().unwrap(),
            &time::format_description::well_known::Rfc3339,
        )
        .unwrap()
    };
    let started = parse(&running["started_at"]);
    let finish = parse(&progress["estimated_finish_at"]);
    assert!(finish > started, "{running}");
    assert_eq!(app.post_job_cancel(&id).await.status(), 202);
    let ended = app.wait_until_finished(&id).await;
    assert!(ended["progress"]["stage"].is_null(), "{ended}");
    assert!(ended["progress"]["estimated_finish_at"].is_null());
}
