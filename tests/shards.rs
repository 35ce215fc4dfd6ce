//! Sharded experiments: every preset's shards, run in any order on any thread count and
//! stored as JSON, assemble to the very bytes of a one-process run; foreign keys and
//! incomplete outputs are refused.

use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use trilab::experiments::{
    AtomicProgress, ExperimentError, ExperimentSpec, MAX_SHARDS, NoProgress, Outcomes,
    ReconstructionRun, SensitivitySpec, ShardKey, ShardOutput, SpecOverrides, UNITS_PER_SHARD,
    assemble, presets, run, run_shard, shards,
};

/// Every distinct preset spec with just enough trials (or runs) for two or more shards, the
/// first boundary inside a (configuration, level) block or a subset.
fn reduced_presets() -> Vec<(String, ExperimentSpec)> {
    let (sensitivity, synthetic, real) = UNITS_PER_SHARD;
    let mut specs: Vec<(String, ExperimentSpec)> = Vec::new();
    for preset in presets() {
        let trials = match &preset.spec {
            ExperimentSpec::Sensitivity(s) => {
                let blocks = (s.configurations.len() * s.levels.len()) as u64;
                (sensitivity + 1).div_ceil(blocks) | 1
            }
            ExperimentSpec::SyntheticReconstruction(_) => synthetic + 7,
            ExperimentSpec::RealReconstruction(s) => {
                (real + 1).div_ceil(s.subsets.len() as u64) | 1
            }
        };
        let spec = preset
            .spec
            .with_overrides(&SpecOverrides {
                trials: Some(trials as usize),
                ..SpecOverrides::default()
            })
            .unwrap();
        if specs.iter().all(|(_, s)| *s != spec) {
            specs.push((preset.id, spec));
        }
    }
    specs
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// A JSON round trip, as through the PostgreSQL store.
fn stored(output: &ShardOutput) -> ShardOutput {
    serde_json::from_str(&serde_json::to_string(output).unwrap()).unwrap()
}

#[test]
fn every_preset_assembles_from_shuffled_shards_to_the_bytes_of_one_run() {
    let (one, two) = (pool(1), pool(2));
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    for (id, spec) in reduced_presets() {
        let direct = serde_json::to_vec(&run(&spec, &NoProgress).unwrap()).unwrap();
        let mut keys = shards(&spec).unwrap();
        assert!(keys.len() >= 2, "{id}: {} shard", keys.len());
        keys.shuffle(&mut rng);
        // Two "replicas" of 1 and 2 threads take the shards in random order.
        let mut outputs: Vec<ShardOutput> = keys
            .iter()
            .map(|key| {
                let replica = if rng.random::<bool>() { &one } else { &two };
                let output = replica.install(|| run_shard(&spec, key, &NoProgress).unwrap());
                assert_eq!(output.key, *key);
                assert_eq!(output.outcomes.len() as u64, key.work());
                stored(&output)
            })
            .collect();
        outputs.shuffle(&mut rng);
        let assembled = serde_json::to_vec(&assemble(&spec, outputs).unwrap()).unwrap();
        assert!(
            assembled == direct,
            "{id}: the assembled result differs from the one-process run"
        );
    }
}

#[test]
fn shards_tile_the_work_in_order() {
    for (id, spec) in reduced_presets() {
        let keys = shards(&spec).unwrap();
        let mut next = 0;
        for (i, key) in keys.iter().enumerate() {
            assert_eq!((key.index, key.start), (i, next), "{id}");
            assert!(key.end > key.start, "{id}: {key} is empty");
            next = key.end;
        }
        assert_eq!(next, spec.with_defaults().work(), "{id}");
    }
    // Paper-size sweeps.
    let count = |id: &str| shards(&trilab::experiments::preset(id).unwrap().spec).unwrap();
    assert_eq!(count("fig3-position").len(), 1);
    assert_eq!(count("fig6-two-camera-scene").len(), 1);
    assert_eq!(count("fig12-fountain-pairs").len(), 2);
    assert_eq!(count("fig14-fountain-three-view-summary").len(), 4);
}

#[test]
fn a_huge_spec_gets_at_most_max_shards() {
    let spec = ExperimentSpec::Sensitivity(SensitivitySpec {
        trials: 100_000,
        levels: (0..200).map(f64::from).collect(),
        ..SensitivitySpec::default()
    });
    let keys = shards(&spec).unwrap();
    assert_eq!(keys.len() as u64, MAX_SHARDS);
    assert_eq!(keys.last().unwrap().end, 3 * 200 * 100_000);
    assert!(keys.iter().all(|k| k.work() == 6_000));
}

#[test]
fn progress_adds_up_to_the_work_and_shards_never_set_a_total() {
    let (_, spec) = &reduced_presets()[0];
    let mut done = 0;
    for key in shards(spec).unwrap() {
        let progress = AtomicProgress::default();
        run_shard(spec, &key, &progress).unwrap();
        assert_eq!(progress.snapshot(), (key.work(), 0), "{key}");
        done += key.work();
    }
    let whole = AtomicProgress::default();
    run(spec, &whole).unwrap();
    assert_eq!(whole.snapshot(), (done, spec.with_defaults().work()));
}

#[test]
fn a_cancelled_shard_stops_with_a_typed_error() {
    let (_, spec) = &reduced_presets()[0];
    let key = shards(spec).unwrap()[0];
    let progress = AtomicProgress::default();
    progress.cancel();
    assert_eq!(
        run_shard(spec, &key, &progress),
        Err(ExperimentError::Cancelled)
    );
    assert_eq!(progress.snapshot().0, 0);
}

#[test]
fn a_key_of_another_spec_is_refused() {
    let (_, spec) = &reduced_presets()[0];
    let keys = shards(spec).unwrap();
    let last = *keys.last().unwrap();
    let foreign = [
        ShardKey {
            index: keys.len(),
            start: last.end,
            end: last.end + 1,
        },
        ShardKey {
            end: last.end + 1,
            ..last
        },
        ShardKey {
            index: 0,
            ..keys[1]
        },
    ];
    for key in foreign {
        let err = run_shard(spec, &key, &NoProgress).unwrap_err();
        assert_eq!(
            err,
            ExperimentError::UnknownShard {
                key,
                shards: keys.len()
            }
        );
        assert_eq!(
            err.to_string(),
            format!(
                "shard {} (units {}..{}) is not a shard of this spec (it has {} shards)",
                key.index,
                key.start,
                key.end,
                keys.len()
            )
        );
    }
    let invalid: ExperimentSpec =
        serde_json::from_str(r#"{"kind": "sensitivity", "trials": 0}"#).unwrap();
    assert!(matches!(
        run_shard(&invalid, &keys[0], &NoProgress),
        Err(ExperimentError::InvalidSpec(_))
    ));
}

#[test]
fn incomplete_or_misshapen_outputs_do_not_assemble() {
    let (_, spec) = &reduced_presets()[0];
    let outputs: Vec<ShardOutput> = shards(spec)
        .unwrap()
        .iter()
        .map(|key| run_shard(spec, key, &NoProgress).unwrap())
        .collect();
    let n = outputs.len();
    let message = |outputs: Vec<ShardOutput>| assemble(spec, outputs).unwrap_err().to_string();

    let mut missing = outputs.clone();
    missing.remove(1);
    assert_eq!(
        message(missing),
        format!(
            "cannot assemble the result: {} is missing ({} of {n} shards given)",
            outputs[1].key,
            n - 1
        )
    );

    let mut twice = outputs.clone();
    twice.push(outputs[0].clone());
    assert_eq!(
        message(twice),
        format!(
            "cannot assemble the result: {} is given twice",
            outputs[0].key
        )
    );

    let mut short = outputs.clone();
    let Outcomes::Values(values) = &mut short[0].outcomes else {
        panic!("a sensitivity shard holds values")
    };
    values.pop();
    assert_eq!(
        message(short),
        format!(
            "cannot assemble the result: {} holds {} outcomes for its {} units",
            outputs[0].key,
            outputs[0].key.work() - 1,
            outputs[0].key.work()
        )
    );

    let mut narrow = outputs.clone();
    let Outcomes::Values(values) = &mut narrow[1].outcomes else {
        panic!("a sensitivity shard holds values")
    };
    let methods = values[2].len();
    values[2].pop();
    assert_eq!(
        message(narrow),
        format!(
            "cannot assemble the result: unit {} of {} has {} method outcomes, the spec has \
             {methods} methods",
            outputs[1].key.start + 2,
            outputs[1].key,
            methods - 1
        )
    );

    let mut wrong_kind = outputs.clone();
    let empty_run = ReconstructionRun {
        methods: Vec::new(),
        adjusted: Vec::new(),
        pose_error: None,
    };
    wrong_kind[0].outcomes = Outcomes::Runs(vec![empty_run; outputs[0].key.work() as usize]);
    assert!(message(wrong_kind).contains("method outcomes"));
    let mut wrong_kind = outputs.clone();
    let methods = match &outputs[0].outcomes {
        Outcomes::Values(v) => v[0].len(),
        Outcomes::Runs(_) => unreachable!(),
    };
    let run = serde_json::json!({"n": 1, "failures": 0, "mean": 1.0, "median": 1.0,
        "std": null, "min": 1.0, "max": 1.0});
    let full_run = ReconstructionRun {
        methods: vec![serde_json::from_value(run).unwrap(); methods],
        adjusted: Vec::new(),
        pose_error: None,
    };
    wrong_kind[0].outcomes = Outcomes::Runs(vec![full_run; outputs[0].key.work() as usize]);
    assert_eq!(
        message(wrong_kind),
        format!(
            "cannot assemble the result: {} holds runs outcomes, a sensitivity spec gives values",
            outputs[0].key
        )
    );

    let mut foreign = outputs.clone();
    foreign[0].key.end += 1;
    assert!(matches!(
        assemble(spec, foreign),
        Err(ExperimentError::UnknownShard { .. })
    ));
    assert!(assemble(spec, outputs).is_ok());
}
