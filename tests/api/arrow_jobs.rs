//! Triangulation jobs submitted as Arrow IPC streams: the input and the result are stored as
//! streams, the result is served as the stored stream or as the JSON a JSON job gives, the
//! input as the JSON request or the stored stream, across a restart, in reruns, downloads
//! and the report page, and with idempotency keys.

use std::io::Cursor;

use arrow_ipc::reader::StreamReader;
use reqwest::Method;
use serde_json::{Value, json};
use trilab::io::arrow::read_observations;

use crate::arrow::{ARROW, arrow_body, get, post, request};
use crate::common::app::{Store, TestApp, problem};

crate::on_each_store!(
    an_arrow_job_keeps_its_streams_and_gives_the_synchronous_answer,
    an_arrow_job_with_fields_gives_the_json_jobs_result_and_downloads,
    an_arrow_job_reruns_as_an_arrow_job,
    an_arrow_submission_is_fingerprinted_by_its_stream,
    a_large_result_is_the_json_of_its_value_from_either_job,
);

/// The id of a submission's `202 Accepted` job.
async fn accepted(response: reqwest::Response) -> String {
    assert_eq!(response.status(), 202, "{}", response.url());
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}

/// Waits for the job of a submission's answer to succeed; its id.
async fn succeeded(app: &TestApp, response: reqwest::Response) -> String {
    let id = accepted(response).await;
    let job = app.wait_until_finished(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    id
}

async fn bytes(response: reqwest::Response, content_type: &str) -> Vec<u8> {
    assert_eq!(response.status(), 200, "{}", response.url());
    assert_eq!(response.headers()["content-type"], content_type);
    response.bytes().await.unwrap().to_vec()
}

/// The media types of a job's stored input and result, read from the store itself.
async fn stored_types(app: &TestApp, id: &str) -> (String, Option<String>) {
    let store = app.backing.open_store().await;
    let id = id.parse().unwrap();
    let input = store.input(id).await.unwrap().media_type;
    let result = store.result(id).await.unwrap().map(|r| r.media_type);
    (input, result)
}

async fn an_arrow_job_keeps_its_streams_and_gives_the_synchronous_answer(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(11, true);
    body["methods"] = json!(["midpoint", "l2"]);
    let sync_arrow = bytes(
        post(&app, "/v1/triangulate", ARROW, ARROW, arrow_body(&body)).await,
        ARROW,
    )
    .await;
    let sync_json: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let json_job = succeeded(&app, app.post_triangulations(&body).await).await;
    let id = succeeded(
        &app,
        post(&app, "/v1/triangulations", ARROW, "*/*", arrow_body(&body)).await,
    )
    .await;
    assert_eq!(
        stored_types(&app, &id).await,
        (ARROW.to_owned(), Some(ARROW.to_owned()))
    );
    if store == Store::File {
        let dir = app.data_dir().join("jobs").join(&id);
        let mut files: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        files.sort();
        assert_eq!(
            files,
            ["figures", "input.arrow", "job.json", "result.arrow"]
        );
    }
    let json_result = bytes(app.get_job_result(&json_job).await, "application/json").await;
    let json_input = bytes(app.get_job_input(&json_job).await, "application/json").await;

    let app = TestApp::spawn_in(app.stop().await, |_| {}).await;
    let result = format!("/v1/jobs/{id}/result");
    assert_eq!(
        bytes(get(&app, &result, ARROW).await, ARROW).await,
        sync_arrow
    );
    let as_json = bytes(
        get(&app, &result, "application/json").await,
        "application/json",
    )
    .await;
    assert_eq!(
        serde_json::from_slice::<Value>(&as_json).unwrap(),
        sync_json
    );
    assert_eq!(as_json, json_result, "the bytes of the JSON job's result");
    // One method's batch, and the other formats, are made from the stream.
    let l2 = bytes(
        get(&app, &format!("{result}?format=arrow&method=l2"), "*/*").await,
        ARROW,
    )
    .await;
    let l2 = StreamReader::try_new(Cursor::new(l2), None).unwrap();
    let batches: Vec<_> = l2.collect::<Result<_, _>>().unwrap();
    assert_eq!(batches.len(), 1);
    assert_eq!(batches[0].num_rows(), 11);
    let csv = get(&app, &format!("{result}?format=csv&method=midpoint"), "*/*").await;
    let csv = String::from_utf8(bytes(csv, "text/csv; charset=utf-8").await).unwrap();
    assert_eq!(csv.lines().count(), 12);
    let positions = get(&app, &format!("{result}?fields=position"), "*/*").await;
    let positions: Value = positions.json().await.unwrap();
    assert_eq!(
        positions["results"][1]["points"][1],
        json!({"id": "p1", "position": sync_json["results"][1]["points"][1]["position"]})
    );

    let input = format!("/v1/jobs/{id}/input");
    let as_json = bytes(get(&app, &input, "*/*").await, "application/json").await;
    assert_eq!(as_json, json_input, "the bytes of the JSON job's input");
    let stream = bytes(get(&app, &input, ARROW).await, ARROW).await;
    let table = read_observations(&stream).unwrap();
    let sent = read_observations(&arrow_body(&body)).unwrap();
    assert_eq!(
        (&table.point, &table.camera, &table.u, &table.v),
        (&sent.point, &sent.camera, &sent.u, &sent.v)
    );
    let meta: Value = serde_json::from_str(table.request.as_deref().unwrap()).unwrap();
    assert_eq!(meta["methods"], json!(["midpoint", "l2"]));
    assert_eq!(meta["points"][1], json!({"id": "p1"}));

    let report = app
        .request(Method::GET, &format!("/v1/jobs/{id}/report"), None)
        .await;
    assert_eq!(report.status(), 200);
    let page = report.text().await.unwrap();
    assert!(page.contains("l2") && page.contains("... 6 more"), "{page}");
}

async fn an_arrow_job_with_fields_gives_the_json_jobs_result_and_downloads(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(8, false);
    body["methods"] = json!(["midpoint", "dlt"]);
    let path = "/v1/triangulations?fields=depths,status";
    let id = succeeded(
        &app,
        post(&app, path, ARROW, "*/*", arrow_body(&body)).await,
    )
    .await;
    let json_job = succeeded(
        &app,
        post(
            &app,
            path,
            "application/json",
            "*/*",
            serde_json::to_vec(&body).unwrap(),
        )
        .await,
    )
    .await;
    let of = |id: &str| format!("/v1/jobs/{id}/result");
    let arrow_json = bytes(get(&app, &of(&id), "*/*").await, "application/json").await;
    let json_json = bytes(get(&app, &of(&json_job), "*/*").await, "application/json").await;
    assert_eq!(arrow_json, json_json);
    // The stored stream holds the fields asked for.
    let stream = bytes(get(&app, &of(&id), ARROW).await, ARROW).await;
    let reader = StreamReader::try_new(Cursor::new(stream), None).unwrap();
    let names: Vec<String> = reader
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(
        names,
        ["method", "status", "point", "id", "x", "y", "z", "depths"]
    );
    let ply = get(&app, &format!("{}?format=ply&method=dlt", of(&id)), "*/*").await;
    assert_eq!(bytes(ply, "application/x-ply").await[..3], *b"ply");
    problem(
        get(&app, &format!("{}?fields=depths", of(&id)), "*/*").await,
        400,
    )
    .await;
}

async fn an_arrow_job_reruns_as_an_arrow_job(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(6, true);
    body["methods"] = json!(["midpoint"]);
    let id = succeeded(
        &app,
        post(&app, "/v1/triangulations", ARROW, "*/*", arrow_body(&body)).await,
    )
    .await;
    let result = |id: &str| format!("/v1/jobs/{id}/result");
    let first = bytes(get(&app, &result(&id), ARROW).await, ARROW).await;

    let again = succeeded(&app, app.post_job_rerun(&id, None).await).await;
    assert_eq!(stored_types(&app, &again).await.0, ARROW);
    assert_eq!(
        bytes(get(&app, &result(&again), ARROW).await, ARROW).await,
        first
    );

    let patch = json!({"methods": ["dlt"], "options": {"fields": ["position"]}});
    let patched = succeeded(&app, app.post_job_rerun(&id, Some(&patch)).await).await;
    assert_eq!(stored_types(&app, &patched).await.0, ARROW);
    body["methods"] = json!(["dlt"]);
    body["options"]["fields"] = json!(["position"]);
    let expected: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let got: Value = app.get_job_result(&patched).await.json().await.unwrap();
    assert_eq!(got, expected);

    // A patch giving what a stream cannot hold (a camera by id) makes a JSON job.
    let by_id = json!({"points": [{"observations": [
        {"camera": 0, "pixel": body["points"][1]["observations"][0]["pixel"]},
        {"camera": "cam1", "pixel": body["points"][1]["observations"][1]["pixel"]}]}]});
    let json_job = succeeded(&app, app.post_job_rerun(&id, Some(&by_id)).await).await;
    assert_eq!(
        stored_types(&app, &json_job).await,
        (
            "application/json".to_owned(),
            Some("application/json".to_owned())
        )
    );
    let refused = app
        .post_job_rerun(&id, Some(&json!({"methods": ["no-such"]})))
        .await;
    let problem = problem(refused, 422).await;
    assert_eq!(problem["pointer"], "/methods/0", "{problem}");
}

async fn an_arrow_submission_is_fingerprinted_by_its_stream(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let body = request(4, false);
    let keyed = |content_type: &'static str, bytes: Vec<u8>| {
        app.client
            .post(format!("{}/v1/triangulations", app.address))
            .header("content-type", content_type)
            .header("idempotency-key", "k-1")
            .body(bytes)
            .send()
    };
    let first = accepted(keyed(ARROW, arrow_body(&body)).await.unwrap()).await;
    let again = accepted(keyed(ARROW, arrow_body(&body)).await.unwrap()).await;
    assert_eq!(first, again);
    let mut other = body.clone();
    other["methods"] = json!(["l2"]);
    problem(keyed(ARROW, arrow_body(&other)).await.unwrap(), 422).await;
    // The same request as JSON is another submission: its input is stored as JSON.
    let json = serde_json::to_vec(&body).unwrap();
    problem(keyed("application/json", json).await.unwrap(), 422).await;
}

async fn a_large_result_is_the_json_of_its_value_from_either_job(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(700, true);
    body["methods"] = json!(["midpoint", "dlt"]);
    let sync: Value = app.post_triangulate(&body).await.json().await.unwrap();
    // A JSON job's result is the document as a `Value` writes it: keys sorted.
    let expected = serde_json::to_vec(&sync).unwrap();
    let json_job = succeeded(&app, app.post_triangulations(&body).await).await;
    let arrow_job = succeeded(
        &app,
        post(&app, "/v1/triangulations", ARROW, "*/*", arrow_body(&body)).await,
    )
    .await;
    for id in [json_job, arrow_job] {
        let result = bytes(app.get_job_result(&id).await, "application/json").await;
        assert!(result == expected, "job {id}: not the bytes of the value");
    }
}
