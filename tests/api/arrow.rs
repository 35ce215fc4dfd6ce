//! Arrow IPC streams on `POST /v1/triangulate`, `POST /v1/triangulations` and
//! `GET /v1/jobs/{id}/result`: an Arrow request gives the JSON request's result, an Arrow
//! result holds the JSON result's numbers for every method and field, bad streams are 4xx
//! problems, and `fields` selects what a result holds.

use std::io::Cursor;

use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int8Type, Int32Type, UInt32Type, UInt64Type};
use arrow_array::{Array, ArrayRef, RecordBatch, StringArray};
use arrow_ipc::reader::StreamReader;
use reqwest::Method;
use serde_json::{Value, json};
use trilab::io::arrow::{ObservationTable, write_observations};

use crate::common::app::{Store, TestApp, problem};
use crate::common::bodies::{camera, pixel, point};

crate::on_each_store!(
    arrow_results_hold_the_json_numbers_for_every_method_and_field,
    an_arrow_request_gives_the_json_requests_result,
    bad_arrow_requests_are_problems_naming_the_column_and_row,
    accept_and_content_type_are_negotiated,
    fields_select_the_points_fields_of_a_json_result,
    a_job_keeps_its_fields_and_gives_its_result_in_arrow,
);

pub(crate) const ARROW: &str = "application/vnd.apache.arrow.stream";

/// A request of `n` points seen by 2 views, or by 2 or 3 views in turn (`mixed`), pixels
/// off by a little, the last point behind the cameras.
pub(crate) fn request(n: usize, mixed: bool) -> Value {
    let points: Vec<Value> = (0..n)
        .map(|i| {
            let mut p = point(i);
            if i == n - 1 {
                p[2] = -9.0;
            }
            let views = if mixed && i % 2 == 1 { 3 } else { 2 };
            let observations: Vec<Value> = (0..views)
                .map(|c| {
                    let [u, v] = pixel(c, p);
                    let off = 0.01 * ((i * 7 + c * 3) % 5) as f64;
                    json!({"camera": c, "pixel": [u + off, v - off]})
                })
                .collect();
            if i % 3 == 0 {
                json!({"observations": observations})
            } else {
                json!({"id": format!("p{i}"), "observations": observations})
            }
        })
        .collect();
    json!({"cameras": [camera(0), camera(1), camera(2)], "points": points,
           "options": {"covariance": true}})
}

/// The Arrow body of a JSON request: its observations as rows, the rest (and the ids) as
/// the metadata's JSON.
pub(crate) fn arrow_body(request: &Value) -> Vec<u8> {
    let mut table = ObservationTable::default();
    let mut meta = request.clone();
    let mut ids = Vec::new();
    for (i, p) in request["points"].as_array().unwrap().iter().enumerate() {
        ids.push(json!({"id": p["id"]}));
        for o in p["observations"].as_array().unwrap() {
            table.point.push(i as u32);
            table.camera.push(o["camera"].as_u64().unwrap() as u32);
            table.u.push(o["pixel"][0].as_f64().unwrap());
            table.v.push(o["pixel"][1].as_f64().unwrap());
        }
    }
    meta["points"] = Value::Array(ids);
    table.request = Some(meta.to_string());
    write_observations(&table).unwrap()
}

pub(crate) async fn post(
    app: &TestApp,
    path: &str,
    content_type: &str,
    accept: &str,
    body: Vec<u8>,
) -> reqwest::Response {
    app.client
        .post(format!("{}{path}", app.address))
        .header("content-type", content_type)
        .header("accept", accept)
        .body(body)
        .send()
        .await
        .unwrap()
}

pub(crate) async fn get(app: &TestApp, path: &str, accept: &str) -> reqwest::Response {
    app.client
        .get(format!("{}{path}", app.address))
        .header("accept", accept)
        .send()
        .await
        .unwrap()
}

/// The batches and schema metadata of an Arrow response.
async fn read_arrow(response: reqwest::Response) -> (Vec<RecordBatch>, Value) {
    assert_eq!(response.status(), 200, "{}", response.url());
    assert_eq!(response.headers()["content-type"], ARROW);
    let bytes = response.bytes().await.unwrap();
    let reader = StreamReader::try_new(Cursor::new(bytes.to_vec()), None).unwrap();
    let meta = reader.schema().metadata()["trilab.results"].clone();
    let batches = reader.collect::<Result<Vec<_>, _>>().unwrap();
    (batches, serde_json::from_str(&meta).unwrap())
}

fn column<'a>(batch: &'a RecordBatch, name: &str) -> &'a ArrayRef {
    batch
        .column_by_name(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

fn floats(array: &dyn Array, row: usize) -> Value {
    let array = array.as_primitive::<Float64Type>();
    if array.is_null(row) {
        Value::Null
    } else {
        json!(array.value(row))
    }
}

fn float_list(array: &ArrayRef, row: usize) -> Value {
    let list = array.as_list::<i32>().value(row);
    Value::Array((0..list.len()).map(|k| floats(&list, k)).collect())
}

/// Asserts that `batches` hold exactly what the JSON `results` hold.
fn assert_same(batches: &[RecordBatch], meta: &Value, results: &Value) {
    let results = results["results"].as_array().unwrap();
    assert_eq!(batches.len(), results.len());
    for (k, (batch, result)) in batches.iter().zip(results).enumerate() {
        assert_eq!(meta[k]["method"], result["method"]);
        assert_eq!(meta[k]["summary"], result["summary"]);
        let method = column(batch, "method").as_dictionary::<Int32Type>();
        let names = method
            .values()
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        let status = column(batch, "status").as_dictionary::<Int8Type>();
        let statuses = status
            .values()
            .as_any()
            .downcast_ref::<StringArray>()
            .unwrap();
        let points = result["points"].as_array().unwrap();
        assert_eq!(batch.num_rows(), points.len());
        for (row, p) in points.iter().enumerate() {
            let at = format!("{} point {row}", result["method"]);
            assert_eq!(
                json!(names.value(method.keys().value(row) as usize)),
                result["method"]
            );
            assert_eq!(
                json!(statuses.value(status.keys().value(row) as usize)),
                p["status"],
                "{at}"
            );
            assert_eq!(
                column(batch, "point")
                    .as_primitive::<UInt32Type>()
                    .value(row) as usize,
                row
            );
            let id = column(batch, "id").as_string::<i32>();
            assert_eq!(
                if id.is_null(row) {
                    Value::Null
                } else {
                    json!(id.value(row))
                },
                p["id"],
                "{at}"
            );
            let position: Vec<Value> = ["x", "y", "z"]
                .iter()
                .map(|axis| floats(column(batch, axis), row))
                .collect();
            match &p["position"] {
                Value::Null => assert!(position.iter().all(Value::is_null), "{at}"),
                xyz => assert_eq!(&Value::Array(position), xyz, "{at}"),
            }
            for list in ["reprojection_errors_px", "angular_errors_deg", "depths"] {
                assert_eq!(float_list(column(batch, list), row), p[list], "{at} {list}");
            }
            assert_eq!(
                floats(column(batch, "parallax_deg"), row),
                p["parallax_deg"]
            );
            let covariance = column(batch, "covariance").as_fixed_size_list();
            let expected: Value = match &p["covariance"] {
                Value::Null => Value::Null,
                c => Value::Array(
                    c.as_array()
                        .unwrap()
                        .iter()
                        .flat_map(|r| r.as_array().unwrap().clone())
                        .collect(),
                ),
            };
            let got = if covariance.is_null(row) {
                Value::Null
            } else {
                let values = covariance.value(row);
                Value::Array((0..9).map(|k| floats(&values, k)).collect())
            };
            assert_eq!(got, expected, "{at} covariance");
            if let Some(certificate) = batch.column_by_name("optimality_certificate") {
                let o = &p["optimality"];
                let certificate = certificate.as_string::<i32>();
                let got = (!certificate.is_null(row)).then(|| certificate.value(row));
                assert_eq!(
                    got.map(|c| json!(c)).unwrap_or(Value::Null),
                    o["certificate"],
                    "{at}"
                );
                assert_eq!(floats(column(batch, "optimality_cost"), row), o["cost"]);
                assert_eq!(floats(column(batch, "optimality_gap"), row), o["gap"]);
                let starts = column(batch, "optimality_starts").as_primitive::<UInt64Type>();
                let starts = (!starts.is_null(row)).then(|| json!(starts.value(row)));
                assert_eq!(starts.unwrap_or(Value::Null), o["starts"], "{at}");
                let moved = column(batch, "optimality_moved").as_boolean();
                let moved = (!moved.is_null(row)).then(|| json!(moved.value(row)));
                assert_eq!(moved.unwrap_or(Value::Null), o["moved"], "{at}");
            } else {
                assert!(p.get("optimality").is_none(), "{at}");
            }
        }
    }
}

/// Every method id, and whether it takes more than two views.
async fn methods(app: &TestApp) -> Vec<(String, bool)> {
    let listed: Value = app.get_methods().await.json().await.unwrap();
    listed
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["id"].as_str().unwrap().to_owned(),
                m["views"].get("at_least").is_some(),
            )
        })
        .collect()
}

async fn arrow_results_hold_the_json_numbers_for_every_method_and_field(store: Store) {
    let app = TestApp::spawn(store).await;
    let methods = methods(&app).await;
    for mixed in [false, true] {
        let mut body = request(9, mixed);
        let ids: Vec<&str> = methods
            .iter()
            .filter(|(_, many)| *many || !mixed)
            .map(|(id, _)| id.as_str())
            .collect();
        body["methods"] = json!(ids);
        let json_body = serde_json::to_vec(&body).unwrap();
        let response = post(
            &app,
            "/v1/triangulate",
            "application/json",
            "application/json",
            json_body.clone(),
        )
        .await;
        assert_eq!(response.status(), 200);
        let expected: Value = response.json().await.unwrap();
        let (batches, meta) = read_arrow(
            post(
                &app,
                "/v1/triangulate",
                "application/json",
                ARROW,
                json_body,
            )
            .await,
        )
        .await;
        assert_same(&batches, &meta, &expected);
    }
}

async fn an_arrow_request_gives_the_json_requests_result(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(12, true);
    body["methods"] = json!(["midpoint", "l2", "dlt"]);
    let expected: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let response = post(
        &app,
        "/v1/triangulate",
        ARROW,
        "application/json",
        arrow_body(&body),
    )
    .await;
    assert_eq!(response.status(), 200);
    assert_eq!(response.json::<Value>().await.unwrap(), expected);
    let (batches, meta) =
        read_arrow(post(&app, "/v1/triangulate", ARROW, ARROW, arrow_body(&body)).await).await;
    assert_same(&batches, &meta, &expected);
    // The same through `format=arrow`, one method's batch alone with `method=`.
    let response = post(
        &app,
        "/v1/triangulate?format=arrow&method=l2",
        ARROW,
        "*/*",
        arrow_body(&body),
    )
    .await;
    let (batches, meta) = read_arrow(response).await;
    let l2 = json!({"results": [expected["results"][1].clone()]});
    assert_same(&batches, &meta, &l2);
}

/// A table of two points, `edit`ed, as an Arrow body with the two cameras' metadata.
fn edited(edit: impl FnOnce(&mut ObservationTable)) -> Vec<u8> {
    let mut table = ObservationTable {
        request: Some(json!({"cameras": [camera(0), camera(1)]}).to_string()),
        point: vec![0, 0, 1, 1],
        camera: vec![0, 1, 0, 1],
        u: vec![320.0, 260.0, 330.0, 270.0],
        v: vec![240.0, 240.0, 250.0, 250.0],
    };
    edit(&mut table);
    write_observations(&table).unwrap()
}

/// An Arrow stream of arbitrary columns (for types the table writer does not make).
fn stream_of(columns: Vec<(&str, ArrayRef)>, metadata: &str) -> Vec<u8> {
    use std::collections::HashMap;
    use std::sync::Arc;
    let fields: Vec<arrow_schema::Field> = columns
        .iter()
        .map(|(name, array)| arrow_schema::Field::new(*name, array.data_type().clone(), true))
        .collect();
    let schema = Arc::new(arrow_schema::Schema::new_with_metadata(
        fields,
        HashMap::from([("trilab.request".to_owned(), metadata.to_owned())]),
    ));
    let batch = RecordBatch::try_new(
        Arc::clone(&schema),
        columns.into_iter().map(|(_, a)| a).collect(),
    )
    .unwrap();
    let mut writer = arrow_ipc::writer::StreamWriter::try_new(Vec::new(), &schema).unwrap();
    writer.write(&batch).unwrap();
    writer.into_inner().unwrap()
}

async fn bad_arrow_requests_are_problems_naming_the_column_and_row(store: Store) {
    use arrow_array::{Float64Array, Int64Array, UInt32Array};
    use std::sync::Arc;
    let app = TestApp::spawn(store).await;
    let cameras = json!({"cameras": [camera(0), camera(1)]}).to_string();
    let good = edited(|_| {});
    let uint = |v: Vec<u32>| Arc::new(UInt32Array::from(v)) as ArrayRef;
    let float = |v: Vec<f64>| Arc::new(Float64Array::from(v)) as ArrayRef;
    let cases: Vec<(Vec<u8>, u16, &str, &str)> = vec![
        (
            good[..good.len() - 20].to_vec(),
            400,
            "",
            "malformed arrow stream",
        ),
        (b"not arrow".to_vec(), 400, "", "malformed arrow stream"),
        (
            stream_of(
                vec![
                    (
                        "point",
                        Arc::new(Int64Array::from(vec![0i64, 0])) as ArrayRef,
                    ),
                    ("camera", uint(vec![0, 1])),
                    ("u", float(vec![1.0, 2.0])),
                    ("v", float(vec![1.0, 2.0])),
                ],
                &cameras,
            ),
            422,
            "/observations",
            "column 'point': must be uint32, got int64",
        ),
        (
            stream_of(
                vec![
                    ("point", uint(vec![0, 0])),
                    ("camera", uint(vec![0, 1])),
                    ("u", float(vec![1.0, 2.0])),
                ],
                &cameras,
            ),
            422,
            "/observations",
            "column 'v': missing",
        ),
        (
            edited(|t| t.point = vec![0, 1, 0, 1]),
            422,
            "/observations/2/point",
            "column 'point', row 2: point 0 appears again",
        ),
        (
            edited(|t| t.camera[3] = 2),
            422,
            "/observations/3/camera",
            "column 'camera', row 3: camera index 2 out of range (there are 2 cameras)",
        ),
        (
            edited(|t| t.u[1] = f64::INFINITY),
            422,
            "/observations/1/u",
            "column 'u', row 1: must be finite",
        ),
        (
            edited(|t| t.request = Some("{\"cameras\": [".to_owned())),
            400,
            "",
            "malformed json: trilab.request",
        ),
        (
            edited(|t| t.request = None),
            422,
            "",
            "the schema metadata has no 'trilab.request'",
        ),
        (
            edited(|t| {
                t.request = Some(
                    json!({"cameras": [camera(0), camera(1)], "points": [{"id": "a"}]}).to_string(),
                )
            }),
            422,
            "/observations/2/point",
            "column 'point', row 2: point index 1 out of range (the metadata gives 1 point ids)",
        ),
        (
            edited(|t| {
                t.request = Some(
                    json!({"cameras": [camera(0), camera(1)],
                    "points": [{"id": "a", "observations": []}, {}]})
                    .to_string(),
                )
            }),
            422,
            "/points/0/observations",
            "the observations of an arrow request are its table's rows",
        ),
        (
            edited(|t| {
                t.request = Some(
                    json!({"cameras": [camera(0), camera(1)], "methods": ["nope"]}).to_string(),
                )
            }),
            422,
            "/methods/0",
            "",
        ),
    ];
    for (k, (body, status, pointer, detail)) in cases.into_iter().enumerate() {
        let response = post(&app, "/v1/triangulate", ARROW, "application/json", body).await;
        let problem = problem(response, status).await;
        assert!(
            problem["detail"].as_str().unwrap().starts_with(detail),
            "case {k}: {problem}"
        );
        if !pointer.is_empty() {
            assert_eq!(problem["pointer"], pointer, "case {k}: {problem}");
        }
    }
}

async fn accept_and_content_type_are_negotiated(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = serde_json::to_vec(&request(3, false)).unwrap();
    let refused = post(
        &app,
        "/v1/triangulate",
        "application/json",
        "text/html",
        body.clone(),
    )
    .await;
    let refused = problem(refused, 406).await;
    assert_eq!(refused["type"], "/problems/not-acceptable");
    assert!(
        refused["detail"].as_str().unwrap().contains(ARROW),
        "{refused}"
    );
    let preferred = post(
        &app,
        "/v1/triangulate",
        "application/json",
        "application/json;q=0.5, application/vnd.apache.arrow.stream",
        body.clone(),
    )
    .await;
    assert_eq!(preferred.headers()["content-type"], ARROW);
    let browser = post(
        &app,
        "/v1/triangulate",
        "application/json",
        "text/html, */*;q=0.8",
        body.clone(),
    )
    .await;
    assert_eq!(browser.headers()["content-type"], "application/json");
    let text = post(&app, "/v1/triangulate", "text/plain", "*/*", body).await;
    let text = problem(text, 415).await;
    assert_eq!(
        text["detail"],
        "content type must be application/json or application/vnd.apache.arrow.stream"
    );
}

async fn fields_select_the_points_fields_of_a_json_result(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(4, false);
    let full: Value = app.post_triangulate(&body).await.json().await.unwrap();
    body["options"]["fields"] = json!(["status", "position"]);
    let asked: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let by_query = {
        let mut body = body.clone();
        body["options"].as_object_mut().unwrap().remove("fields");
        app.request(
            Method::POST,
            "/v1/triangulate?fields=position,status",
            Some(&body),
        )
        .await
        .json::<Value>()
        .await
        .unwrap()
    };
    assert_eq!(asked, by_query);
    assert_eq!(
        asked["results"][0]["summary"],
        full["results"][0]["summary"]
    );
    for (got, all) in asked["results"][0]["points"]
        .as_array()
        .unwrap()
        .iter()
        .zip(full["results"][0]["points"].as_array().unwrap())
    {
        let mut expected = json!({"position": all["position"], "status": all["status"]});
        if !all["id"].is_null() {
            expected["id"] = all["id"].clone();
        }
        assert_eq!(got, &expected);
    }
    let both = app
        .request(Method::POST, "/v1/triangulate?fields=depths", Some(&body))
        .await;
    let both = problem(both, 400).await;
    assert!(
        both["detail"].as_str().unwrap().contains("not both"),
        "{both}"
    );
    body["options"]["fields"] = json!(["status", "colour"]);
    let unknown = problem(app.post_triangulate(&body).await, 422).await;
    assert_eq!(unknown["pointer"], "/options/fields/1");
    assert!(
        unknown["detail"]
            .as_str()
            .unwrap()
            .starts_with("unknown field 'colour': give one of position")
    );
    let (batches, _) = read_arrow(
        post(
            &app,
            "/v1/triangulate?fields=parallax_deg",
            "application/json",
            ARROW,
            serde_json::to_vec(&request(4, false)).unwrap(),
        )
        .await,
    )
    .await;
    let names: Vec<String> = batches[0]
        .schema()
        .fields()
        .iter()
        .map(|f| f.name().clone())
        .collect();
    assert_eq!(
        names,
        [
            "method",
            "status",
            "point",
            "id",
            "x",
            "y",
            "z",
            "parallax_deg"
        ]
    );
}

async fn a_job_keeps_its_fields_and_gives_its_result_in_arrow(store: Store) {
    let app = TestApp::spawn(store).await;
    let mut body = request(7, true);
    body["methods"] = json!(["midpoint", "l2"]);
    let expected: Value = app.post_triangulate(&body).await.json().await.unwrap();
    let submitted = post(
        &app,
        "/v1/triangulations?fields=depths,status",
        ARROW,
        "*/*",
        arrow_body(&body),
    )
    .await;
    assert_eq!(submitted.status(), 202);
    let job: Value = submitted.json().await.unwrap();
    let id = job["id"].as_str().unwrap().to_owned();
    assert_eq!(app.wait_until_finished(&id).await["status"], "succeeded");
    let input: Value = app.get_job_input(&id).await.json().await.unwrap();
    assert_eq!(input["options"]["fields"], json!(["status", "depths"]));
    let result: Value = app.get_job_result(&id).await.json().await.unwrap();
    let point = &result["results"][1]["points"][1];
    assert_eq!(
        point,
        &json!({"id": "p1", "status": expected["results"][1]["points"][1]["status"],
                "depths": expected["results"][1]["points"][1]["depths"]})
    );
    let (batches, meta) =
        read_arrow(get(&app, &format!("/v1/jobs/{id}/result"), ARROW).await).await;
    assert_eq!(meta[1]["summary"], expected["results"][1]["summary"]);
    assert!(batches[0].column_by_name("depths").is_some());
    assert!(batches[0].column_by_name("parallax_deg").is_none());
    let refused = get(&app, &format!("/v1/jobs/{id}/result?fields=depths"), "*/*").await;
    problem(refused, 400).await;
    let other = get(&app, &format!("/v1/jobs/{id}/result"), "text/csv").await;
    problem(other, 406).await;
}
