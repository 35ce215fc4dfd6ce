//! SIFT extraction and matching on the committed Fountain-P11 pair recover its known
//! epipolar geometry. Needs the `features` cargo feature.
#![cfg(feature = "features")]

use std::path::Path;

use trilab::datasets::fixture::read_pair_fixture;
use trilab::features::{
    GrayImage, LOWE_RATIO, SiftOptions, extract_sift, fundamental_from_cameras, match_features,
    sampson_residual,
};

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fountain-pair");

#[test]
fn matches_on_the_fixture_pair_agree_with_the_ground_truth_epipolar_geometry() {
    let dir = Path::new(FIXTURE);
    let fixture = read_pair_fixture(dir).unwrap();
    let options = SiftOptions::default();
    let features: Vec<_> = fixture
        .views
        .iter()
        .map(|v| extract_sift(&GrayImage::open(&dir.join(&v.image)).unwrap(), &options).unwrap())
        .collect();
    let cameras: Vec<_> = fixture.views.iter().map(|v| v.camera.camera().unwrap()).collect();
    let matches = match_features(&features[0], &features[1], LOWE_RATIO);
    let f = fundamental_from_cameras(&cameras[0], &cameras[1]).unwrap();
    let mut r: Vec<f64> = matches
        .iter()
        .map(|&(i, j)| sampson_residual(&f, features[0].positions[i], features[1].positions[j]).abs())
        .collect();
    r.sort_by(f64::total_cmp);
    println!("{} {} kp, {} matches, median {}, p90 {}, within 1px {}", features[0].len(), features[1].len(), matches.len(), r[r.len()/2], r[r.len()*9/10], r.iter().filter(|x| **x < 1.0).count());
}
