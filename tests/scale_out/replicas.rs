//! Two replica processes on one database.

use std::time::Duration;

use serde_json::Value;
use sqlx::Connection;

use crate::common::replica::{
    Replica, database, result_bytes, single_process_result, submit, sweep,
};

#[tokio::test(flavor = "multi_thread")]
async fn a_sweep_submitted_to_one_replica_is_listed_followed_and_fetched_on_the_other() {
    let Some(backing) = database().await else {
        return;
    };
    let a = Replica::spawn(&backing, 1);
    let b = Replica::spawn(&backing, 1);
    let id = submit(&a.app, &sweep(1000)).await;

    let listed: Value = b
        .app
        .get_jobs("kind=experiment")
        .await
        .json()
        .await
        .unwrap();
    assert_eq!(listed["total"], 1);
    assert_eq!(listed["jobs"][0]["id"], id.as_str());

    let events = b.app.get_job_events(&id).await;
    let (last_name, last) = events.last().unwrap();
    assert_eq!(
        (last_name.as_str(), last["status"].as_str()),
        ("end", Some("succeeded"))
    );
    let done: Vec<u64> = events
        .iter()
        .map(|(_, e)| e["progress"]["done"].as_u64().unwrap())
        .collect();
    assert!(done.windows(2).all(|w| w[0] <= w[1]), "{done:?}");
    assert_eq!(last["progress"]["done"], last["progress"]["total"]);

    let on_b = result_bytes(&b.app, &id).await;
    assert_eq!(on_b, result_bytes(&a.app, &id).await);
    assert!(
        on_b == single_process_result(&sweep(1000)).await,
        "the sharded result differs from the single-process one"
    );
    let figures: Vec<Value> = b.app.get_job_figures(&id).await.json().await.unwrap();
    assert!(!figures.is_empty());
    let name = figures[0]["name"].as_str().unwrap();
    assert_eq!(a.app.get_job_figure(&id, name).await.status(), 200);
}

#[tokio::test(flavor = "multi_thread")]
async fn a_replica_killed_mid_sweep_leaves_it_to_the_other_with_the_same_result() {
    let Some(backing) = database().await else {
        return;
    };
    let doomed = Replica::spawn(&backing, 2);
    let survivor = Replica::spawn(&backing, 1);
    let mut db = sqlx::PgConnection::connect(backing.database_url.as_deref().unwrap())
        .await
        .unwrap();
    // Long enough (24 shards) for the kill to land mid-sweep.
    let id = submit(&survivor.app, &sweep(4_000)).await;
    // Kill once a quarter is done and more shards run than the survivor has workers: the
    // doomed replica holds at least one lease.
    let start = std::time::Instant::now();
    loop {
        let (done, total, running): (i64, i64, i64) = sqlx::query_as(
            "SELECT progress_done, progress_total, (SELECT count(*) FROM job_shards \
             WHERE job_id = jobs.id AND status = 'running') FROM jobs WHERE id = $1::uuid",
        )
        .bind(&id)
        .fetch_one(&mut db)
        .await
        .unwrap();
        assert!(done < total, "the sweep ended before the kill");
        if 4 * done >= total && running >= 2 {
            break;
        }
        assert!(start.elapsed() < Duration::from_secs(120));
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    doomed.kill();

    // The assembly's paired statistics over 120 000 trials (2 000 bootstrap resamples per
    // contrast) take tens of seconds on the debug build: more on a loaded machine.
    let job = survivor
        .app
        .wait_for_job(&id, Duration::from_secs(400), |job| {
            matches!(
                job["status"].as_str(),
                Some("succeeded" | "failed" | "cancelled")
            )
        })
        .await;
    assert_eq!(job["status"], "succeeded", "{job}");
    let attempts: i32 =
        sqlx::query_scalar("SELECT max(attempts) FROM job_shards WHERE job_id = $1::uuid")
            .bind(&id)
            .fetch_one(&mut db)
            .await
            .unwrap();
    assert!(
        attempts >= 2,
        "no shard of the killed replica was run again"
    );
    assert!(
        result_bytes(&survivor.app, &id).await == single_process_result(&sweep(4_000)).await,
        "the result after the kill differs from the single-process one"
    );
}

#[tokio::test(flavor = "multi_thread")]
async fn a_sweep_on_a_dataset_uploaded_to_one_replica_runs_on_the_other() {
    let Some(backing) = database().await else {
        return;
    };
    let a = Replica::spawn(&backing, 0);
    let b = Replica::spawn(&backing, 1);
    let mut dataset: Value =
        serde_json::from_str(include_str!("../../data/fountain-p11/dataset.json")).unwrap();
    let mut tracks: Value =
        serde_json::from_str(include_str!("../../data/fountain-p11/tracks.json")).unwrap();
    dataset["id"] = "my-fountain".into();
    tracks["dataset"] = "my-fountain".into();
    let upload = serde_json::json!({"dataset": dataset, "tracks": tracks});
    assert_eq!(a.app.post_dataset(&upload).await.status(), 201);
    // 2 subsets of 200 runs: 2 shards of real_reconstruction runs.
    let sweep = |dataset: &str| {
        serde_json::json!({"spec": {"kind": "real_reconstruction", "dataset": dataset,
            "subsets": [[0, 1], [3, 4]], "runs": 200, "methods": ["midpoint", "l2"]}})
    };
    let id = submit(&a.app, &sweep("my-fountain")).await;
    let job = b.app.wait_until_finished(&id).await;
    assert_eq!(job["status"], "succeeded", "{job}");
    assert_eq!(job["progress"]["total"], 400);

    let mut on_b: Value = serde_json::from_slice(&result_bytes(&b.app, &id).await).unwrap();
    assert_eq!(on_b["spec"]["dataset"], "my-fountain");
    on_b["spec"]["dataset"] = "fountain-p11".into();
    let bundled: Value =
        serde_json::from_slice(&single_process_result(&sweep("fountain-p11")).await).unwrap();
    assert_eq!(
        on_b, bundled,
        "the uploaded files sweep as the bundled ones"
    );
}
