//! The `real_reconstruction` sweep on the bundled Fountain-P11 data: presets run, results
//! are complete and deterministic across thread counts, figures name every method, bad
//! specs are rejected with a pointer to the field, and a dataset of another source runs as
//! the bundled one.

use std::sync::Arc;

use trilab::datasets::{
    BundledDatasets, Dataset, DatasetError, DatasetSource, FOUNTAIN_P11_ID, bundled,
};
use trilab::experiments::{
    ALL_SUBSETS, ExperimentSpec, NoProgress, RealReconstructionSpec, SpecOverrides, assemble_with,
    figures, preset, run, run_shard_with, run_with, shards_with,
};

fn with_runs(id: &str, runs: usize) -> ExperimentSpec {
    preset(id)
        .unwrap()
        .spec
        .with_overrides(&SpecOverrides {
            trials: Some(runs),
            ..SpecOverrides::default()
        })
        .unwrap()
}

#[test]
fn the_real_presets_run_every_subset_and_method_and_draw_their_figures() {
    for (id, subsets) in [
        ("fig12-fountain-pairs", 36),
        ("fig14-fountain-three-view-summary", 84),
    ] {
        let runs = 2;
        let result = run(&with_runs(id, runs), &NoProgress).unwrap();
        assert_eq!(result.kind, "real_reconstruction");
        assert_eq!(result.configurations.len(), subsets + 1, "{id}");
        assert_eq!(result.series.len(), (subsets + 1) * result.methods.len());
        for series in &result.series {
            let expected = if series.configuration == ALL_SUBSETS {
                subsets * runs
            } else {
                runs
            };
            assert_eq!(
                series.values.len(),
                expected,
                "{id} {}",
                series.configuration
            );
            assert_eq!(series.statistics.n + series.statistics.failures, expected);
            // Real correspondences are noisy: no method reconstructs them exactly, and
            // every run with a result has a finite positive mean error.
            assert!(
                series
                    .values
                    .iter()
                    .flatten()
                    .all(|v| v.is_finite() && *v > 0.0)
            );
        }
        // One pose record per run, subset by subset, labelled like the series.
        assert_eq!(result.poses.len(), subsets * runs, "{id}");
        for (unit, pose) in result.poses.iter().enumerate() {
            assert_eq!(pose.run, unit % runs);
            assert_eq!(pose.configuration, result.configurations[unit / runs]);
            let error = pose.pose_error.expect("the pipeline estimated the poses");
            assert!(error.rotation_error_deg >= 0.0 && error.rotation_error_deg <= 180.0);
            assert!(
                error.translation_direction_error_deg >= 0.0
                    && error.translation_direction_error_deg <= 180.0
            );
        }
        let drawn = figures(&result);
        let names: Vec<&str> = drawn.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["real_subsets", "real_summary"]);
        for figure in &drawn {
            assert!(figure.svg.starts_with("<svg") && figure.svg.trim_end().ends_with("</svg>"));
            for method in &result.methods {
                assert!(
                    figure.svg.contains(method.as_str()),
                    "{id} {} lacks {method}",
                    figure.name
                );
            }
        }
    }
}

#[test]
fn real_results_do_not_depend_on_the_thread_count() {
    let spec = with_runs("fig13-fountain-two-view-summary", 2);
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run(&spec, &NoProgress).unwrap())
    };
    let one = serde_json::to_string(&on(1)).unwrap();
    let two = serde_json::to_string(&on(2)).unwrap();
    assert_eq!(one, two);
}

#[test]
fn a_different_reference_method_changes_the_errors_but_keeps_every_run() {
    let ExperimentSpec::RealReconstruction(base) = with_runs("fig13-fountain-two-view-summary", 1)
    else {
        panic!("not a real_reconstruction spec");
    };
    let stored = run(
        &ExperimentSpec::RealReconstruction(base.clone()),
        &NoProgress,
    )
    .unwrap();
    let midpoint = run(
        &ExperimentSpec::RealReconstruction(RealReconstructionSpec {
            reference_method: Some("midpoint".into()),
            ..base
        }),
        &NoProgress,
    )
    .unwrap();
    for (a, b) in stored.series.iter().zip(&midpoint.series) {
        assert_eq!((&a.configuration, &a.method), (&b.configuration, &b.method));
        assert_eq!(a.statistics.n, b.statistics.n);
    }
    assert_ne!(
        stored.series, midpoint.series,
        "the reference points were not replaced"
    );
}

#[test]
fn bad_real_specs_point_at_the_field() {
    let spec = |json: &str| -> ExperimentSpec { serde_json::from_str(json).unwrap() };
    let cases = [
        (
            r#"{"kind": "real_reconstruction", "dataset": "nope"}"#,
            "/dataset: no dataset with id nope",
        ),
        (
            r#"{"kind": "real_reconstruction", "views_per_subset": 1}"#,
            "/views_per_subset: must be between 2 and 9, got 1",
        ),
        (
            r#"{"kind": "real_reconstruction", "subsets": [[0, 1, 2]]}"#,
            "/subsets/0: has 3 views, views_per_subset is 2",
        ),
        (
            r#"{"kind": "real_reconstruction", "subsets": [[0, 0]]}"#,
            "/subsets/0: views [0, 0] repeat a view",
        ),
        (
            r#"{"kind": "real_reconstruction", "subsets": [[0, 9]]}"#,
            "/subsets/0: view 9 out of range (the dataset has 9)",
        ),
        (
            r#"{"kind": "real_reconstruction", "runs": 0}"#,
            "/runs: must be between 1 and 100000, got 0",
        ),
        (
            r#"{"kind": "real_reconstruction", "correspondences": 5}"#,
            "/correspondences: must be at least 8 (the eight-point baseline), got 5",
        ),
        (
            r#"{"kind": "real_reconstruction", "views_per_subset": 3, "methods": ["l1"]}"#,
            "/methods/0: method l1 takes exactly 2 views, but a rig has 3 cameras",
        ),
        (
            r#"{"kind": "real_reconstruction", "reference_method": "l7"}"#,
            "/reference_method: unknown method 'l7'",
        ),
    ];
    for (json, expected) in cases {
        let err = spec(json).validate().unwrap_err().to_string();
        assert!(err.starts_with(expected), "{json}: {err}");
    }
    let err = spec(r#"{"kind": "real_reconstruction", "correspondences": 100000}"#)
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("/correspondences: 100000 exceeds the"),
        "{err}"
    );
    let err =
        spec(r#"{"kind": "real_reconstruction", "subsets": [[0, 8]], "correspondences": 100000}"#)
            .validate()
            .unwrap_err()
            .to_string();
    assert!(err.contains("fewer than correspondences (100000)"), "{err}");
}

/// The bundled Fountain-P11 under another id, and nothing else.
struct Renamed;

impl DatasetSource for Renamed {
    fn dataset(&self, id: &str) -> Result<Arc<Dataset>, DatasetError> {
        if id != "my-fountain" {
            return Err(DatasetError::Unknown(id.to_owned()));
        }
        let mut dataset = bundled(FOUNTAIN_P11_ID)?.clone();
        dataset.info.id = id.to_owned();
        Ok(Arc::new(dataset))
    }
}

#[test]
fn a_sweep_runs_on_the_dataset_its_source_gives_as_on_the_bundled_one() {
    let spec = |dataset: &str| {
        ExperimentSpec::RealReconstruction(RealReconstructionSpec {
            dataset: dataset.to_owned(),
            subsets: vec![vec![0, 1], vec![2, 5]],
            runs: 2,
            methods: vec!["midpoint".into(), "l2".into()],
            ..RealReconstructionSpec::default()
        })
    };
    let mine = run_with(&spec("my-fountain"), &Renamed, &NoProgress).unwrap();
    let mut expected = run(&spec(FOUNTAIN_P11_ID), &NoProgress).unwrap();
    expected.spec = mine.spec.clone();
    assert_eq!(
        serde_json::to_string(&mine).unwrap(),
        serde_json::to_string(&expected).unwrap()
    );
    let keys = shards_with(&spec("my-fountain"), &Renamed).unwrap();
    let outputs = keys
        .iter()
        .map(|k| run_shard_with(&spec("my-fountain"), &Renamed, k, &NoProgress).unwrap())
        .collect();
    assert_eq!(
        assemble_with(&spec("my-fountain"), &Renamed, outputs).unwrap(),
        mine
    );
    let unknown = run_with(&spec("my-fountain"), &BundledDatasets, &NoProgress).unwrap_err();
    assert_eq!(
        unknown.to_string(),
        "invalid spec: /dataset: no dataset with id my-fountain"
    );
    assert_eq!(
        spec("my-fountain")
            .validate_with(&Renamed)
            .map_err(|e| e.to_string()),
        Ok(())
    );
}
