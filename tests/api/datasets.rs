//! `GET /v1/datasets` and `GET /v1/datasets/{id}`: the bundled datasets as the library
//! loads them.

use serde_json::Value;
use trilab::datasets::{FOUNTAIN_P11_ID, bundled, bundled_ids};

use crate::common::app::{Store, TestApp, problem};

crate::on_each_store!(
    the_listing_names_every_bundled_dataset_with_its_counts,
    a_dataset_is_described_with_views_tracks_and_provenance,
    an_unknown_dataset_is_a_404_problem,
);

async fn the_listing_names_every_bundled_dataset_with_its_counts(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app.get_datasets().await;
    assert_eq!(response.status(), 200);
    let list: Vec<Value> = response.json().await.unwrap();
    assert_eq!(list.len(), bundled_ids().len());
    let fountain = &list[0];
    let loaded = bundled(FOUNTAIN_P11_ID).unwrap();
    assert_eq!(fountain["id"], FOUNTAIN_P11_ID);
    assert_eq!(fountain["name"], "Fountain-P11");
    assert_eq!(fountain["view_count"], 9);
    assert_eq!(fountain["track_count"], loaded.tracks.len());
    assert_eq!(fountain["image_size"], serde_json::json!([3072, 2048]));
    assert!(fountain["citation"].as_str().unwrap().contains("Strecha"));
    assert_eq!(fountain["href"], "/v1/datasets/fountain-p11");
}

async fn a_dataset_is_described_with_views_tracks_and_provenance(store: Store) {
    let app = TestApp::spawn(store).await;
    let response = app.get_dataset(FOUNTAIN_P11_ID).await;
    assert_eq!(response.status(), 200);
    let dataset: Value = response.json().await.unwrap();
    let loaded = bundled(FOUNTAIN_P11_ID).unwrap();
    let views = dataset["views"].as_array().unwrap();
    let names: Vec<&str> = views.iter().map(|v| v["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "0001", "0002", "0003", "0004", "0005", "0006", "0007", "0008", "0009"
        ]
    );
    for (view, camera) in views.iter().zip(&loaded.cameras) {
        let center = camera.center();
        for (i, c) in [center.x, center.y, center.z].iter().enumerate() {
            assert!((view["center"][i].as_f64().unwrap() - c).abs() < 1e-9);
        }
        assert_eq!(view["intrinsics"]["fx"], camera.intrinsics().fx);
        let r = camera.cam_from_world().rotation;
        assert_eq!(view["rotation"][1][2], r[(1, 2)], "row-major");
    }
    let histogram: Vec<usize> = dataset["track_length_histogram"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_u64().unwrap() as usize)
        .collect();
    assert_eq!(histogram.len(), 10);
    assert_eq!(histogram.iter().sum::<usize>(), loaded.tracks.len());
    assert_eq!(dataset["track_count"], loaded.tracks.len());
    for (length, count) in histogram.iter().enumerate() {
        let expected = loaded
            .tracks
            .iter()
            .filter(|t| t.observations.len() == length)
            .count();
        assert_eq!(*count, expected, "tracks of length {length}");
    }
    let provenance = &dataset["provenance"];
    assert!(provenance["detector"].as_str().unwrap().contains("SIFT"));
    assert!(
        provenance["reference_points"]
            .as_str()
            .unwrap()
            .contains("l2")
    );
    assert_eq!(provenance["report"]["views"].as_array().unwrap().len(), 9);
    assert!(dataset["citation"].as_str().unwrap().contains("CVPR 2008"));
}

async fn an_unknown_dataset_is_a_404_problem(store: Store) {
    let app = TestApp::spawn(store).await;
    let body = problem(app.get_dataset("fountain-p12").await, 404).await;
    assert_eq!(
        body["detail"],
        "no dataset with id 'fountain-p12' (see GET /v1/datasets)"
    );
    problem(app.get_dataset("%FF").await, 404).await;
    let wrong_method = app
        .request(reqwest::Method::PUT, "/v1/datasets", None)
        .await;
    problem(wrong_method, 405).await;
}
