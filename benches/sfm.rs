//! Structure-from-motion speed on one thread: the minimal five-point solve, the full
//! two-view pipeline on 20 points (essential matrix, pose, triangulation with every method
//! of `Method::ALL`, alignment and evaluation) and the three-camera viewing graph on 20
//! points (three relative poses, rotation and translation averaging, the N-view methods).
//!
//! Run: `cargo bench --bench sfm`.

#[path = "../tests/common/sfm_scenes.rs"]
mod sfm_scenes;

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trilab::sfm::{ReconstructionInput, ReconstructionOptions, five_point, reconstruct};
use trilab::triangulation::{Method, ViewCount};

/// Distinct seeded scenes cycled through.
const SCENES: usize = 64;

fn inputs(cameras: usize, methods: &[Method]) -> Vec<ReconstructionInput> {
    let mut rng = ChaCha8Rng::seed_from_u64(0x5f3_0000 + cameras as u64);
    (0..SCENES)
        .map(|_| sfm_scenes::scene(&mut rng, cameras, 20, 1.0).input(methods.to_vec()))
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sfm");
    group.measurement_time(Duration::from_secs(4));

    let minimal: Vec<[Vec<Vector3<f64>>; 2]> = inputs(2, &[])
        .iter()
        .map(|input| {
            let normalized = |camera: usize| {
                input.tracks[..5]
                    .iter()
                    .map(|t| input.intrinsics[camera].unproject(&t.observations[camera].pixel))
                    .collect()
            };
            [normalized(0), normalized(1)]
        })
        .collect();
    let mut i = 0;
    group.bench_function("five_point_minimal", |b| {
        b.iter(|| {
            i = (i + 1) % SCENES;
            black_box(five_point(
                black_box(&minimal[i][0]),
                black_box(&minimal[i][1]),
            ))
        })
    });

    let options = ReconstructionOptions::default();
    let two_view = inputs(2, Method::ALL);
    let mut i = 0;
    group.bench_function("two_view_pipeline_20_points_all_methods", |b| {
        b.iter(|| {
            i = (i + 1) % SCENES;
            black_box(reconstruct(black_box(&two_view[i]), &options).unwrap())
        })
    });

    let n_view: Vec<Method> = Method::ALL
        .iter()
        .copied()
        .filter(|m| matches!(m.info().views, ViewCount::AtLeast(_)))
        .collect();
    for (name, methods) in [
        ("three_view_graph_20_points", &[][..]),
        ("three_view_pipeline_20_points_n_view_methods", &n_view[..]),
    ] {
        let three_view = inputs(3, methods);
        let mut i = 0;
        group.bench_function(name, |b| {
            b.iter(|| {
                i = (i + 1) % SCENES;
                black_box(reconstruct(black_box(&three_view[i]), &options).unwrap())
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
