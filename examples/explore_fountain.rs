use std::time::Instant;
use trilab::datasets::parse_strecha_camera;
use trilab::features::*;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let downscale: usize = args[1].parse().unwrap();
    let upsample: bool = args[2] == "1";
    let views: Vec<usize> = args[3].split(',').map(|v| v.parse().unwrap()).collect();
    let root = "/work/shared/data/fountain-P11";
    let opts = SiftOptions { downscale, upsample_first_octave: upsample, ..SiftOptions::default() };
    let mut feats = vec![];
    let mut cams = vec![];
    for &v in &views {
        let t = Instant::now();
        let img = GrayImage::open(std::path::Path::new(&format!("{root}/images/{v:04}.jpg"))).unwrap();
        let t_dec = t.elapsed().as_secs_f64();
        let f = extract_sift(&img, &opts).unwrap();
        println!("view {v}: {} kp, decode {:.1}s, total {:.1}s", f.len(), t_dec, t.elapsed().as_secs_f64());
        feats.push(f);
        let txt = std::fs::read_to_string(format!("{root}/gt_dense_cameras/{v:04}.jpg.camera")).unwrap();
        cams.push(parse_strecha_camera("x", &txt).unwrap().camera);
    }
    for a in 0..views.len() {
        for b in a + 1..views.len() {
            let t = Instant::now();
            let m = match_features(&feats[a], &feats[b], LOWE_RATIO);
            let f = fundamental_from_cameras(&cams[a], &cams[b]).unwrap();
            let mut r: Vec<f64> = m.iter().map(|&(i, j)| sampson_residual(&f, feats[a].positions[i], feats[b].positions[j])).collect();
            let mean_signed: f64 = { let inl: Vec<f64> = r.iter().copied().filter(|x| x.abs() < 1.0).collect(); inl.iter().sum::<f64>() / inl.len().max(1) as f64 };
            r.iter_mut().for_each(|x| *x = x.abs());
            r.sort_by(f64::total_cmp);
            let med = r.get(r.len() / 2).copied().unwrap_or(f64::NAN);
            let frac = |t: f64| r.iter().filter(|x| **x < t).count();
            println!("pair {}-{}: {} matches in {:.1}s, median |sampson| {:.3}, <0.5:{} <1:{} <2:{} <4:{}, mean signed(inl) {:.3}", views[a], views[b], m.len(), t.elapsed().as_secs_f64(), med, frac(0.5), frac(1.0), frac(2.0), frac(4.0), mean_signed);
        }
    }
}
