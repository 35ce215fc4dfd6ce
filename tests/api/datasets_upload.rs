//! `POST /v1/datasets`, `DELETE /v1/datasets/{id}`: a dataset of one's own, uploaded as the
//! two files `trilab dataset build` writes, listed beside the bundled ones, kept across
//! restarts, and run by a `real_reconstruction` sweep exactly as the bundled data is.

use serde_json::{Value, json};
use trilab::datasets::FOUNTAIN_P11_ID;

use crate::common::app::{Store, TestApp, problem};

crate::on_each_store!(
    an_uploaded_dataset_is_listed_described_and_sweeps_as_the_bundled_one,
    an_upload_whose_id_exists_is_a_409,
    an_invalid_upload_is_a_422_naming_the_field,
    an_upload_over_the_body_limit_is_a_413,
    deleting_an_upload_removes_it_and_bundled_datasets_cannot_be_deleted,
    a_sweep_naming_no_known_dataset_is_a_422_at_its_dataset,
    an_upload_and_its_queued_sweep_survive_a_restart,
    a_queued_sweep_whose_dataset_is_deleted_fails_saying_so,
    the_documented_example_uploads_and_answers_match_the_published_schemas,
);

/// The id the bundled Fountain-P11 files are uploaded under.
const MINE: &str = "my-fountain";

/// The bundled Fountain-P11 files as an upload body, under the id `id`.
fn fountain_upload(id: &str) -> Value {
    let mut dataset: Value =
        serde_json::from_str(include_str!("../../data/fountain-p11/dataset.json")).unwrap();
    let mut tracks: Value =
        serde_json::from_str(include_str!("../../data/fountain-p11/tracks.json")).unwrap();
    dataset["id"] = json!(id);
    tracks["dataset"] = json!(id);
    json!({"dataset": dataset, "tracks": tracks})
}

/// A two-view dataset with one exact track (`views` cameras on the x axis).
fn toy_upload(id: &str, views: usize) -> Value {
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
            "views": (0..views).map(view).collect::<Vec<_>>()},
        "tracks": {"format": "trilab-dataset/1", "dataset": id,
                   "tracks": [{"point": [0.5, 0, 10], "observations": [[0, 55, 40], [1, 45, 40]]}]}
    })
}

/// A small sweep on `dataset`: two pairs, two runs each, two methods.
fn small_sweep(dataset: &str) -> Value {
    json!({"spec": {"kind": "real_reconstruction", "dataset": dataset,
                    "subsets": [[0, 1], [4, 5]], "runs": 2, "methods": ["midpoint", "l2"]}})
}

async fn upload(app: &TestApp, body: &Value) -> Value {
    let response = app.post_dataset(body).await;
    assert_eq!(response.status(), 201, "upload answered");
    let id = body["dataset"]["id"].as_str().unwrap();
    assert_eq!(
        response.headers()["location"],
        format!("/v1/datasets/{id}").as_str()
    );
    response.json().await.unwrap()
}

async fn submit(app: &TestApp, body: &Value) -> String {
    let response = app.post_experiments(body).await;
    assert_eq!(response.status(), 202);
    let job: Value = response.json().await.unwrap();
    job["id"].as_str().unwrap().to_owned()
}

/// The result of a finished, succeeded job.
async fn result_of(app: &TestApp, id: &str) -> Value {
    let job = app.wait_until_finished(id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    app.get_job_result(id).await.json().await.unwrap()
}

/// `result` with the dataset its spec names replaced by `dataset`.
fn naming(mut result: Value, dataset: &str) -> Value {
    result["spec"]["dataset"] = json!(dataset);
    result
}

async fn an_uploaded_dataset_is_listed_described_and_sweeps_as_the_bundled_one(store: Store) {
    let app = TestApp::spawn(store).await;
    let created = upload(&app, &fountain_upload(MINE)).await;
    assert_eq!(created["id"], MINE);
    assert_eq!(created["origin"], "uploaded");
    assert!(created["uploaded_at"].as_str().unwrap().ends_with('Z'));
    let bundled: Value = app.get_dataset(FOUNTAIN_P11_ID).await.json().await.unwrap();
    assert_eq!(bundled["origin"], "bundled");
    assert_eq!(bundled["uploaded_at"], Value::Null);
    for field in [
        "views",
        "track_count",
        "track_length_histogram",
        "provenance",
    ] {
        assert_eq!(created[field], bundled[field], "{field}");
    }

    let described: Value = app.get_dataset(MINE).await.json().await.unwrap();
    assert_eq!(described, created);
    let list: Vec<Value> = app.get_datasets().await.json().await.unwrap();
    let ids: Vec<(&str, &str)> = list
        .iter()
        .map(|d| (d["id"].as_str().unwrap(), d["origin"].as_str().unwrap()))
        .collect();
    assert!(ids.contains(&(MINE, "uploaded")), "{ids:?}");
    assert!(ids.contains(&(FOUNTAIN_P11_ID, "bundled")), "{ids:?}");
    let mine = list.iter().find(|d| d["id"] == MINE).unwrap();
    assert_eq!(mine["href"], format!("/v1/datasets/{MINE}").as_str());
    assert_eq!(mine["track_count"], bundled["track_count"]);
    assert_eq!(mine["view_count"], 9);
    assert_eq!(mine["uploaded_at"], created["uploaded_at"]);

    let on_mine = submit(&app, &small_sweep(MINE)).await;
    let on_bundled = submit(&app, &small_sweep(FOUNTAIN_P11_ID)).await;
    let mine = result_of(&app, &on_mine).await;
    assert_eq!(mine["spec"]["dataset"], MINE);
    assert_eq!(mine["series"].as_array().unwrap().len(), 2 * 2 + 2);
    assert_eq!(
        naming(mine, FOUNTAIN_P11_ID),
        result_of(&app, &on_bundled).await,
        "same files, same seed: the same result"
    );
}

async fn an_upload_whose_id_exists_is_a_409(store: Store) {
    let app = TestApp::spawn(store).await;
    upload(&app, &toy_upload("toy", 2)).await;
    let again = problem(app.post_dataset(&toy_upload("toy", 2)).await, 409).await;
    assert_eq!(
        again["detail"],
        "dataset toy exists (uploaded): delete it first"
    );
    let bundled = problem(
        app.post_dataset(&fountain_upload(FOUNTAIN_P11_ID)).await,
        409,
    )
    .await;
    assert_eq!(
        bundled["detail"],
        "dataset fountain-p11 exists (bundled with trilab)"
    );
}

async fn an_invalid_upload_is_a_422_naming_the_field(store: Store) {
    let app = TestApp::spawn(store).await;
    let invalid = |pointer: &str, detail: &str| (pointer.to_owned(), detail.to_owned());

    let mut view_out_of_range = fountain_upload(MINE);
    view_out_of_range["tracks"]["tracks"][12]["observations"][0][0] = json!(99);
    let mut outside = fountain_upload(MINE);
    outside["tracks"]["tracks"][3]["observations"][1][1] = json!(5000.0);
    let mut not_a_rotation = toy_upload("toy", 2);
    not_a_rotation["dataset"]["views"][1]["rotation"][2][2] = json!(-1);
    let mut wrong_type = toy_upload("toy", 2);
    wrong_type["tracks"]["tracks"][0]["point"] = json!("here");
    let mut other_dataset = toy_upload("toy", 2);
    other_dataset["tracks"]["dataset"] = json!("other");
    let mut one_view = toy_upload("toy", 2);
    one_view["tracks"]["tracks"][0]["observations"] = json!([[0, 55, 40]]);
    let cases = [
        (
            view_out_of_range,
            "/problems/invalid-dataset",
            invalid("/tracks/tracks/12/observations/0", "view 99 out of range"),
        ),
        (
            outside,
            "/problems/invalid-dataset",
            invalid(
                "/tracks/tracks/3/observations/1",
                "pixel (5000, 1680.866) outside the image",
            ),
        ),
        (
            not_a_rotation,
            "/problems/invalid-dataset",
            invalid("/dataset/views/1", "not a rotation: det = -1.000"),
        ),
        (
            wrong_type,
            "/problems/invalid-body",
            invalid(
                "/tracks/tracks/0/point",
                "invalid type: string \"here\", expected an array of length 3",
            ),
        ),
        (
            other_dataset,
            "/problems/invalid-dataset",
            invalid("/tracks/dataset", "names dataset other"),
        ),
        (
            one_view,
            "/problems/invalid-dataset",
            invalid("/tracks/tracks/0/observations", "fewer than 2 views"),
        ),
        (
            toy_upload("My Scene", 2),
            "/problems/invalid-dataset",
            invalid(
                "/dataset/id",
                "'My Scene' is not a dataset id: 1 to 64 lowercase letters, digits and '-', \
                 starting and ending with a letter or digit",
            ),
        ),
        (
            toy_upload("toy", 21),
            "/problems/limit-exceeded",
            invalid(
                "/dataset/views",
                "an uploaded dataset has 2 to 20 views, got 21",
            ),
        ),
    ];
    for (body, problem_type, (pointer, detail)) in cases {
        let body = problem(app.post_dataset(&body).await, 422).await;
        assert_eq!(
            (body["pointer"].as_str(), body["detail"].as_str()),
            (Some(pointer.as_str()), Some(detail.as_str()))
        );
        assert_eq!(body["type"], problem_type, "{pointer}");
    }
    let malformed = app
        .post_raw(
            "/v1/datasets",
            Some("application/json"),
            b"{\"dataset\": {".to_vec(),
        )
        .await;
    problem(malformed, 400).await;
    let list: Vec<Value> = app.get_datasets().await.json().await.unwrap();
    assert!(list.iter().all(|d| d["origin"] == "bundled"), "none stored");
}

async fn an_upload_over_the_body_limit_is_a_413(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.limits.max_body_bytes = 100_000).await;
    let body = problem(app.post_dataset(&fountain_upload(MINE)).await, 413).await;
    assert_eq!(
        body["detail"],
        "request body exceeds the limit of 100000 bytes"
    );
    problem(app.get_dataset(MINE).await, 404).await;
}

async fn deleting_an_upload_removes_it_and_bundled_datasets_cannot_be_deleted(store: Store) {
    let app = TestApp::spawn(store).await;
    upload(&app, &toy_upload("toy", 2)).await;
    assert_eq!(app.delete_dataset("toy").await.status(), 204);
    let gone = problem(app.get_dataset("toy").await, 404).await;
    assert_eq!(
        gone["detail"],
        "no dataset with id 'toy' (see GET /v1/datasets)"
    );
    problem(app.delete_dataset("toy").await, 404).await;
    let list: Vec<Value> = app.get_datasets().await.json().await.unwrap();
    assert!(list.iter().all(|d| d["id"] != "toy"));
    let bundled = problem(app.delete_dataset(FOUNTAIN_P11_ID).await, 409).await;
    assert_eq!(
        bundled["detail"],
        "dataset fountain-p11 is bundled with trilab and cannot be deleted"
    );
    assert_eq!(app.get_dataset(FOUNTAIN_P11_ID).await.status(), 200);
    upload(&app, &toy_upload("toy", 2)).await;
}

async fn a_sweep_naming_no_known_dataset_is_a_422_at_its_dataset(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let body = problem(app.post_experiments(&small_sweep("nope")).await, 422).await;
    assert_eq!(body["type"], "/problems/invalid-spec");
    assert_eq!(body["pointer"], "/spec/dataset");
    assert_eq!(body["detail"], "no dataset with id nope");
    upload(&app, &toy_upload("toy", 2)).await;
    let mut too_few = small_sweep("toy");
    too_few["spec"]["subsets"] = json!([[0, 1]]);
    let body = problem(app.post_experiments(&too_few).await, 422).await;
    assert_eq!(body["pointer"], "/spec/subsets/0");
    assert_eq!(
        body["detail"],
        "views [0, 1] share 1 tracks, fewer than correspondences (20)"
    );
}

async fn an_upload_and_its_queued_sweep_survive_a_restart(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    let created = upload(&app, &fountain_upload(MINE)).await;
    let queued = submit(&app, &small_sweep(MINE)).await;
    let backing = app.stop().await;

    let app = TestApp::spawn_in(backing, |c| c.workers = 2).await;
    let described: Value = app.get_dataset(MINE).await.json().await.unwrap();
    assert_eq!(described, created);
    let mine = result_of(&app, &queued).await;
    let on_bundled = submit(&app, &small_sweep(FOUNTAIN_P11_ID)).await;
    assert_eq!(
        naming(mine, FOUNTAIN_P11_ID),
        result_of(&app, &on_bundled).await
    );
    problem(app.post_dataset(&fountain_upload(MINE)).await, 409).await;
}

async fn a_queued_sweep_whose_dataset_is_deleted_fails_saying_so(store: Store) {
    let app = TestApp::spawn_with(store, |c| c.workers = 0).await;
    upload(&app, &fountain_upload(MINE)).await;
    let queued = submit(&app, &small_sweep(MINE)).await;
    assert_eq!(app.delete_dataset(MINE).await.status(), 204);
    let backing = app.stop().await;

    let app = TestApp::spawn_in(backing, |c| c.workers = 1).await;
    let job = app.wait_until_finished(&queued).await;
    assert_eq!(job["status"], "failed", "{job}");
    assert_eq!(
        job["error"],
        "dataset my-fountain no longer exists: it was deleted after the job was submitted"
    );
}

/// A validator of the OpenAPI component `name`.
fn validator(openapi: &Value, name: &str) -> jsonschema::Validator {
    let schema = json!({
        "$ref": format!("#/components/schemas/{name}"),
        "components": openapi["components"],
    });
    jsonschema::validator_for(&schema).expect("the schema compiles")
}

async fn the_documented_example_uploads_and_answers_match_the_published_schemas(store: Store) {
    let app = TestApp::spawn(store).await;
    let openapi: Value = app.get_openapi().await.json().await.unwrap();
    let example = &openapi["components"]["schemas"]["DatasetUploadDto"]["example"];
    let created = upload(&app, example).await;
    assert_eq!(created["id"], "toy-pair");
    let dataset = validator(&openapi, "DatasetDto");
    assert!(dataset.is_valid(&created), "{created}");
    let listed: Value = app.get_datasets().await.json().await.unwrap();
    let summary = validator(&openapi, "DatasetSummaryDto");
    for entry in listed.as_array().unwrap() {
        assert!(summary.is_valid(entry), "{entry}");
    }
    let documented = &openapi["paths"]["/v1/datasets"]["post"]["responses"]["409"]["content"]["application/problem+json"]
        ["example"];
    let mut again = example.clone();
    again["dataset"]["id"] = json!("my-scene");
    again["tracks"]["dataset"] = json!("my-scene");
    upload(&app, &again).await;
    let conflict = problem(app.post_dataset(&again).await, 409).await;
    assert_eq!(&conflict, documented);
}
