#!/usr/bin/env python3
"""A real COLMAP model of six Fountain-P11 views, made by COLMAP's own SfM (pycolmap).

Run from the repository root, with the dataset at ../shared/data/fountain-P11 (or pass
--data DIR):
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/fountain_colmap_model.py
It writes tests/fixtures/fountain-colmap/:
- cameras.txt, images.txt, points3D.txt: the largest reconstruction, in COLMAP's text format
  (the trivial rigs.txt / frames.txt that COLMAP 4 also writes are not kept: a model without
  them reads back with one trivial rig per camera and one frame per image);
- source_images.txt: which Fountain-P11 image each COLMAP image is, with its SHA256;
- reference.json: per 3D point, the reprojection cost of COLMAP's point and of a per-point
  Levenberg-Marquardt re-optimisation with the cameras fixed (the oracle of trilab's N-view
  re-triangulation);
- README.md: provenance, options and the figures measured.

What it does:
1. Views 0002 to 0007 (six consecutive views in the middle of the sweep, all facing the
   fountain, neighbouring baselines short enough for SIFT; they include the pair 0005/0006
   of tests/fixtures/fountain-pair) are decoded by OpenCV (colour), box-downscaled by 4 to
   768 x 512 (cv2.INTER_AREA, an exact 4 x 4 mean at an integer factor) and written as PNG
   to a temporary folder.
2. pycolmap on the CPU: SIFT extraction (COLMAP defaults, one SIMPLE_RADIAL camera shared
   by all images, focal prior 1.2 * 768 since PNGs have no EXIF), exhaustive matching
   (brute-force CPU matcher, ratio 0.8, cross-check, RANSAC-verified two-view geometry),
   incremental mapping (COLMAP defaults).
3. The reconstruction with most registered images (then most points) is written as text,
   read back, and every figure below is computed from the read-back model, so the oracle
   is that of the committed files.
4. For every point: COLMAP's stored ERROR (mean reprojection error over the track, px), the
   recomputed cost sum_i |img_from_cam(cam_from_world_i * X) - x_i|^2 (px^2, distorted
   pixels, pycolmap's Camera.img_from_cam), and scipy.optimize.least_squares (method 'lm',
   ftol = xtol = gtol = 1e-15, analytic SIMPLE_RADIAL Jacobian, residuals from pycolmap)
   from COLMAP's point with the cameras fixed.

Determinism: every thread count is 1 (extraction, matching, RANSAC, mapping, bundle
adjustment) and every random seed is fixed (pycolmap.set_random_seed, RANSAC, the mapper,
the triangulator), so on one machine with these pinned wheels a second run rewrites the same
bytes (checked). JPEG decoding, the downscale and SIFT are deterministic functions of the
input; what may differ on another CPU is the last bits of floating-point results where
Eigen / Ceres / OpenBLAS pick SIMD kernels by processor, and that can change which matches
survive a threshold and so the model. The reference figures are deterministic functions of
the committed text files.
"""

import argparse
import hashlib
import json
import os
import shutil
import sys
import tempfile
import time

import cv2
import numpy as np
import pycolmap
import scipy
from scipy.optimize import least_squares

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_DATA = os.path.join(os.path.dirname(ROOT), "shared", "data", "fountain-P11")
OUTPUT = os.path.join(ROOT, "tests", "fixtures", "fountain-colmap")
VIEWS = ["0002", "0003", "0004", "0005", "0006", "0007"]
DOWNSCALE = 4
SEED = 20260617
CAMERA_MODEL = "SIMPLE_RADIAL"
LM_TOL = 1e-15
MAX_POINTS3D_BYTES = 1_500_000
MODEL_FILES = ["cameras.txt", "images.txt", "points3D.txt"]


def sha256sums(data):
    sums = {}
    with open(os.path.join(data, "SHA256SUMS")) as f:
        for line in f:
            digest, name = line.split()
            sums[os.path.normpath(name)] = digest
    return sums


def file_sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def downscale_views(data, out_dir):
    """Decodes each view, box-downscales it by DOWNSCALE and writes NNNN.png to out_dir."""
    sizes = set()
    for view in VIEWS:
        img = cv2.imread(os.path.join(data, "images", view + ".jpg"), cv2.IMREAD_COLOR)
        if img is None:
            sys.exit(f"cannot read {view}.jpg under {data}/images")
        h, w = img.shape[:2]
        if h % DOWNSCALE or w % DOWNSCALE:
            sys.exit(f"{view}.jpg: {w} x {h} is not a multiple of {DOWNSCALE}")
        small = cv2.resize(img, (w // DOWNSCALE, h // DOWNSCALE), interpolation=cv2.INTER_AREA)
        cv2.imwrite(os.path.join(out_dir, view + ".png"), small)
        sizes.add((w, h, small.shape[1], small.shape[0]))
    (size,) = sizes
    return size


def options():
    reader = pycolmap.ImageReaderOptions()
    reader.camera_model = CAMERA_MODEL

    extraction = pycolmap.FeatureExtractionOptions()
    extraction.num_threads = 1
    extraction.use_gpu = False

    matching = pycolmap.FeatureMatchingOptions()
    matching.num_threads = 1
    matching.use_gpu = False
    matching.sift.cpu_brute_force_matcher = True

    verification = pycolmap.TwoViewGeometryOptions()
    verification.ransac.random_seed = SEED
    verification.ransac.num_threads = 1

    pipeline = pycolmap.IncrementalPipelineOptions()
    pipeline.num_threads = 1
    pipeline.random_seed = SEED
    pipeline.mapper.num_threads = 1
    pipeline.mapper.random_seed = SEED
    pipeline.triangulation.random_seed = SEED
    return reader, extraction, matching, verification, pipeline


def run_sfm(image_dir, work_dir):
    reader, extraction, matching, verification, pipeline = options()
    database = os.path.join(work_dir, "database.db")
    sparse = os.path.join(work_dir, "sparse")
    os.makedirs(sparse)
    pycolmap.set_random_seed(SEED)
    pycolmap.extract_features(
        database,
        image_dir,
        image_names=[v + ".png" for v in VIEWS],
        camera_mode=pycolmap.CameraMode.SINGLE,
        reader_options=reader,
        extraction_options=extraction,
        device=pycolmap.Device.cpu,
    )
    pycolmap.match_exhaustive(
        database,
        matching_options=matching,
        verification_options=verification,
        device=pycolmap.Device.cpu,
    )
    with pycolmap.Database.open(database) as db:
        num_keypoints = {img.name: db.num_keypoints_for_image(img.image_id) for img in db.read_all_images()}
    models = pycolmap.incremental_mapping(database, image_dir, sparse, options=pipeline)
    if not models:
        sys.exit("incremental mapping made no model")
    best = max(models.values(), key=lambda r: (r.num_reg_images(), r.num_points3D()))
    return best, len(models), num_keypoints, (reader, extraction, matching, verification, pipeline)


# ---- the oracle: per-point cost and re-optimisation with fixed cameras ----------------------


def observations(rec, point):
    """(cameras, poses, pixels) of a point's track."""
    obs = []
    for el in point.track.elements:
        image = rec.image(el.image_id)
        obs.append((image.camera, image.cam_from_world(), np.asarray(image.points2D[el.point2D_idx].xy, float)))
    return obs


def residuals(x, obs):
    r = np.empty(2 * len(obs))
    for i, (camera, pose, xy) in enumerate(obs):
        proj = camera.img_from_cam(pose * x, check_cheirality=False)
        r[2 * i : 2 * i + 2] = np.asarray(proj, float).reshape(2) - xy
    return r


def simple_radial_jacobian(x, obs):
    """d residual / d X for SIMPLE_RADIAL (f, cx, cy, k): u = f * a * (1 + k r^2) + cx."""
    J = np.empty((2 * len(obs), 3))
    for i, (camera, pose, _) in enumerate(obs):
        f, _, _, k = camera.params
        R = pose.rotation.matrix()
        pc = R @ x + pose.translation
        z = pc[2]
        a, b = pc[0] / z, pc[1] / z
        r2 = a * a + b * b
        d_ab = np.array([[1 / z, 0, -a / z], [0, 1 / z, -b / z]])
        d_dist = (1 + k * r2) * np.eye(2) + 2 * k * np.outer([a, b], [a, b])
        J[2 * i : 2 * i + 2] = f * d_dist @ d_ab @ R
    return J


def simple_radial_project(x, camera, pose):
    f, cx, cy, k = camera.params
    pc = pose.rotation.matrix() @ x + pose.translation
    a, b = pc[0] / pc[2], pc[1] / pc[2]
    s = 1 + k * (a * a + b * b)
    return np.array([f * a * s + cx, f * b * s + cy])


def oracle(rec):
    """Per point: stored ERROR, recomputed cost, LM cost and point."""
    out = {}
    worst_model_gap = 0.0
    worst_jac_gap = 0.0
    for pid in sorted(rec.point3D_ids()):
        point = rec.point3D(pid)
        obs = observations(rec, point)
        x0 = np.asarray(point.xyz, float)
        r0 = residuals(x0, obs)
        cost0 = float(r0 @ r0)
        mean_err = float(np.mean(np.hypot(r0[0::2], r0[1::2])))
        for camera, pose, _ in obs:
            gap = np.abs(simple_radial_project(x0, camera, pose) - np.asarray(camera.img_from_cam(pose * x0)).reshape(2))
            worst_model_gap = max(worst_model_gap, float(gap.max()))
        if pid % 97 == 0:  # spot check of the analytic Jacobian against central differences
            h = 1e-6 * max(1.0, np.abs(x0).max())
            Jn = np.stack([(residuals(x0 + h * e, obs) - residuals(x0 - h * e, obs)) / (2 * h) for e in np.eye(3)], axis=1)
            Ja = simple_radial_jacobian(x0, obs)
            worst_jac_gap = max(worst_jac_gap, float(np.abs(Jn - Ja).max() / np.abs(Ja).max()))
        sol = least_squares(
            residuals,
            x0,
            jac=simple_radial_jacobian,
            method="lm",
            ftol=LM_TOL,
            xtol=LM_TOL,
            gtol=LM_TOL,
            max_nfev=10000,
            args=(obs,),
        )
        r1 = residuals(sol.x, obs)
        J1 = simple_radial_jacobian(sol.x, obs)
        step = np.linalg.lstsq(J1, -r1, rcond=None)[0]
        gn_gain = float(r1 @ r1 - np.sum((r1 + J1 @ step) ** 2)) / max(float(r1 @ r1), 1e-300)
        out[pid] = {
            "track_length": len(obs),
            "colmap_error_px": float(point.error),
            "recomputed_error_px": mean_err,
            "colmap_cost_px2": cost0,
            "lm_cost_px2": float(r1 @ r1),
            "lm_xyz": [float(v) for v in sol.x],
            "colmap_xyz": [float(v) for v in x0],
            "nfev": int(sol.nfev),
            "status": int(sol.status),
            "gn_rel_gain": gn_gain,
        }
    return out, worst_model_gap, worst_jac_gap


# ---- sanity check against the dataset's ground truth ---------------------------------------


def gt_centre(data, view):
    with open(os.path.join(data, "gt_dense_cameras", view + ".jpg.camera")) as f:
        rows = [list(map(float, line.split())) for line in f if line.strip()]
    return np.array(rows[7])


def similarity_residual(src, dst):
    """Umeyama: RMS of |s R src + t - dst| after the best similarity, and the scale s."""
    ms, md = src.mean(0), dst.mean(0)
    a, b = src - ms, dst - md
    U, S, Vt = np.linalg.svd(b.T @ a / len(src))
    D = np.diag([1, 1, np.sign(np.linalg.det(U @ Vt))])
    R = U @ D @ Vt
    s = np.trace(np.diag(S) @ D) / (a**2).sum(1).mean()
    res = (s * (R @ a.T)).T - b
    return float(np.sqrt((res**2).sum(1).mean())), float(s)


# ---- writing --------------------------------------------------------------------------------


def g17(x):
    return float(f"{x:.17g}")


def stats(values):
    v = np.asarray(values, float)
    return {"min": float(v.min()), "median": float(np.median(v)), "mean": float(v.mean()), "max": float(v.max())}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", default=DEFAULT_DATA, help="the Fountain-P11 folder (default ../shared/data/fountain-P11)")
    parser.add_argument("--out", default=OUTPUT, help="output folder (default tests/fixtures/fountain-colmap)")
    args = parser.parse_args()
    t_start = time.perf_counter()

    sums = sha256sums(args.data)
    sources = []
    for view in VIEWS:
        rel = os.path.join("images", view + ".jpg")
        digest = file_sha256(os.path.join(args.data, rel))
        if sums.get(rel) != digest:
            sys.exit(f"{rel}: SHA256 {digest} differs from SHA256SUMS ({sums.get(rel)})")
        sources.append((view, rel, digest))

    with tempfile.TemporaryDirectory(prefix="fountain-colmap-") as tmp:
        image_dir = os.path.join(tmp, "images")
        os.makedirs(image_dir)
        full_w, full_h, w, h = downscale_views(args.data, image_dir)
        rec, num_models, num_keypoints, opts = run_sfm(image_dir, tmp)
        t_sfm = time.perf_counter() - t_start

        text_dir = os.path.join(tmp, "text")
        os.makedirs(text_dir)
        rec.write_text(text_dir)
        os.makedirs(args.out, exist_ok=True)
        for name in MODEL_FILES:
            shutil.copyfile(os.path.join(text_dir, name), os.path.join(args.out, name))

    size = os.path.getsize(os.path.join(args.out, "points3D.txt"))
    if size > MAX_POINTS3D_BYTES:
        sys.exit(f"points3D.txt is {size} bytes (> {MAX_POINTS3D_BYTES}): lower the feature count")

    # Everything below comes from the committed files, read back.
    model = pycolmap.Reconstruction()
    model.read_text(args.out)
    (camera,) = model.cameras.values()
    if camera.model_name != CAMERA_MODEL:
        sys.exit(f"camera model {camera.model_name}, expected {CAMERA_MODEL}")
    images = sorted(model.images.values(), key=lambda im: im.image_id)
    view_of = {v + ".png": (v, rel, digest) for v, rel, digest in sources}

    t0 = time.perf_counter()
    points, model_gap, jac_gap = oracle(model)
    t_oracle = time.perf_counter() - t0

    c_cost = np.array([p["colmap_cost_px2"] for p in points.values()])
    l_cost = np.array([p["lm_cost_px2"] for p in points.values()])
    track = np.array([p["track_length"] for p in points.values()])
    err_gap = max(abs(p["colmap_error_px"] - p["recomputed_error_px"]) for p in points.values())
    improved = l_cost < c_cost
    worse = l_cost > c_cost
    rel_dec = np.where(c_cost > 0, (c_cost - l_cost) / np.where(c_cost > 0, c_cost, 1), 0.0)
    moved = np.array([np.linalg.norm(np.subtract(p["lm_xyz"], p["colmap_xyz"])) for p in points.values()])
    depth = []
    for pid, p in points.items():
        el = model.point3D(pid).track.elements[0]
        depth.append(float((model.image(el.image_id).cam_from_world() * np.array(p["colmap_xyz"]))[2]))
    moved_rel = moved / np.array(depth)

    centres = np.array([im.projection_center() for im in images])
    gt = np.array([gt_centre(args.data, view_of[im.name][0]) for im in images])
    centre_rms, scale = similarity_residual(centres, gt)
    baseline = float(np.mean(np.linalg.norm(np.diff(gt, axis=0), axis=1)))

    num_obs = model.compute_num_observations()
    summary = {
        "images_registered": model.num_reg_images(),
        "images_input": len(VIEWS),
        "reconstructions": num_models,
        "points3D": model.num_points3D(),
        "observations": num_obs,
        "mean_track_length": model.compute_mean_track_length(),
        "mean_observations_per_image": model.compute_mean_observations_per_reg_image(),
        "mean_reprojection_error_px": model.compute_mean_reprojection_error(),
        "track_length_histogram": {str(n): int((track == n).sum()) for n in range(2, len(VIEWS) + 1)},
        "max_abs_stored_minus_recomputed_error_px": err_gap,
        "max_numpy_vs_pycolmap_projection_px": model_gap,
        "max_rel_analytic_vs_numeric_jacobian": jac_gap,
        "colmap_cost_px2": stats(c_cost),
        "lm_cost_px2": stats(l_cost),
        "points_improved": int(improved.sum()),
        "points_unchanged": int((l_cost == c_cost).sum()),
        "points_worse": int(worse.sum()),
        "relative_cost_decrease": stats(rel_dec),
        "absolute_cost_decrease_px2": stats(c_cost - l_cost),
        "lm_displacement_over_depth": stats(moved_rel),
        "max_gauss_newton_rel_gain_at_lm": max(p["gn_rel_gain"] for p in points.values()),
        "lm_nfev": stats([p["nfev"] for p in points.values()]),
        "lm_status": {str(s): sum(1 for p in points.values() if p["status"] == s) for s in sorted({p["status"] for p in points.values()})},
        "camera": {"model": camera.model_name, "width": camera.width, "height": camera.height, "params": [float(v) for v in camera.params]},
        "gt_focal_downscaled_px": [2759.48 / DOWNSCALE, 2764.16 / DOWNSCALE],
        "centre_rms_after_similarity_to_gt_m": centre_rms,
        "gt_mean_neighbour_baseline_m": baseline,
        "keypoints": num_keypoints,
    }

    reference = {
        "description": (
            "Per 3D point of cameras.txt/images.txt/points3D.txt in this folder: colmap_cost_px2, the sum over "
            "its track of the squared distance in distorted pixels between the observation and pycolmap's "
            "Camera.img_from_cam(cam_from_world * X) at COLMAP's point; lm_cost_px2 and lm_xyz, the same cost "
            "and the point after scipy.optimize.least_squares (method 'lm', ftol = xtol = gtol = 1e-15) from "
            "COLMAP's point with every camera fixed. Written by scripts/fountain_colmap_model.py."
        ),
        "pycolmap": pycolmap.__version__,
        "scipy": scipy.__version__,
        "summary": {
            k: summary[k]
            for k in ["points3D", "observations", "points_improved", "points_unchanged", "points_worse", "relative_cost_decrease"]
        },
        "points": {
            str(pid): {
                "colmap_cost_px2": g17(p["colmap_cost_px2"]),
                "lm_cost_px2": g17(p["lm_cost_px2"]),
                "lm_xyz": [g17(v) for v in p["lm_xyz"]],
            }
            for pid, p in points.items()
        },
    }
    with open(os.path.join(args.out, "reference.json"), "w") as f:
        head = {k: v for k, v in reference.items() if k != "points"}
        body = json.dumps(head, indent=1)[:-2]  # without the closing brace
        f.write(body + ',\n "points": {\n')
        f.write(",\n".join(f"  {json.dumps(k)}:{json.dumps(v, separators=(',', ':'))}" for k, v in reference["points"].items()))
        f.write("\n }\n}\n")
    json.load(open(os.path.join(args.out, "reference.json")))  # well-formed

    with open(os.path.join(args.out, "source_images.txt"), "w") as f:
        f.write("# IMAGE_ID NAME SOURCE SHA256 (SOURCE relative to the Fountain-P11 folder)\n")
        for im in images:
            v, rel, digest = view_of[im.name]
            f.write(f"{im.image_id} {im.name} {rel} {digest}\n")

    t_total = time.perf_counter() - t_start
    write_readme(args.out, summary, sources, images, view_of, opts, (full_w, full_h, w, h))
    print(json.dumps(summary, indent=1))
    print(f"sfm {t_sfm:.1f} s, oracle {t_oracle:.1f} s, total {t_total:.1f} s")
    for name in MODEL_FILES + ["source_images.txt", "reference.json", "README.md"]:
        print(f"{name}: {os.path.getsize(os.path.join(args.out, name))} bytes")


def write_readme(out, s, sources, images, view_of, opts, size):
    reader, extraction, matching, verification, pipeline = opts
    full_w, full_h, w, h = size
    f_, cx, cy, k = s["camera"]["params"]
    rd = s["relative_cost_decrease"]
    lines = [
        "# fountain-colmap: a COLMAP model of six Fountain-P11 views",
        "",
        "A sparse model made by COLMAP's own incremental SfM (pycolmap "
        f"{pycolmap.__version__}, CPU) from six consecutive views of Fountain-P11 (Strecha, von Hansen, "
        "Van Gool, Fua, Thoennessen, CVPR 2008; cite it when results are shown), and the per-point "
        "oracle of trilab's N-view re-triangulation. Written by `scripts/fountain_colmap_model.py`; "
        "do not edit by hand.",
        "",
        "| file | content |",
        "|---|---|",
        "| `cameras.txt`, `images.txt`, `points3D.txt` | the model in COLMAP's text format (full precision) |",
        "| `source_images.txt` | `IMAGE_ID NAME SOURCE SHA256`: the Fountain-P11 image each COLMAP image is |",
        "| `reference.json` | per point id: `colmap_cost_px2`, `lm_cost_px2`, `lm_xyz` (below) |",
        "",
        "## Source images",
        "",
        f"Views {VIEWS[0]} to {VIEWS[-1]} of the dataset's `images/` ({full_w} x {full_h} JPEG, undistorted), checked "
        "against its `SHA256SUMS`: six consecutive views in the middle of the sweep, all facing the fountain, "
        "with neighbouring baselines short enough for SIFT, and including the pair 0005/0006 of "
        "`tests/fixtures/fountain-pair`.",
        "",
        "| IMAGE_ID | NAME | source | SHA256 |",
        "|---|---|---|---|",
    ]
    for im in images:
        v, rel, digest = view_of[im.name]
        lines.append(f"| {im.image_id} | {im.name} | `{rel}` | `{digest}` |")
    lines += [
        "",
        f"Each is decoded in colour by OpenCV {cv2.__version__}, box-downscaled by {DOWNSCALE} to {w} x {h} "
        f"(`cv2.resize`, `INTER_AREA`: the exact mean of each {DOWNSCALE} x {DOWNSCALE} block) and given to "
        "COLMAP as a PNG. Pixel coordinates in the model are COLMAP's: (0, 0) is the top-left corner "
        f"of the {w} x {h} image, the centre of the top-left pixel is (0.5, 0.5).",
        "",
        "## COLMAP options",
        "",
        f"- Extraction: SIFT on the CPU, COLMAP's defaults (max_num_features {extraction.sift.max_num_features}, "
        f"first_octave {extraction.sift.first_octave}, peak_threshold {extraction.sift.peak_threshold:.6g}, "
        f"edge_threshold {extraction.sift.edge_threshold:g}), num_threads 1. One camera shared by all "
        f"images (`CameraMode.SINGLE`), model `{CAMERA_MODEL}` (f, cx, cy, k: one radial term), set "
        f"explicitly (it is also COLMAP's default); no EXIF, so the focal prior is "
        f"{reader.default_focal_length_factor:g} x {max(w, h)} px.",
        f"- Matching: exhaustive, brute-force CPU matcher, max_ratio {matching.sift.max_ratio:g}, "
        f"max_distance {matching.sift.max_distance:g}, cross_check {matching.sift.cross_check}, num_threads 1; "
        f"two-view geometry by RANSAC (max_error {verification.ransac.max_error:g} px, "
        f"min_num_inliers {verification.min_num_inliers}, random_seed {SEED}, num_threads 1).",
        f"- Mapping: incremental, COLMAP's defaults (filter_max_reproj_error "
        f"{pipeline.mapper.filter_max_reproj_error:g} px, filter_min_tri_angle {pipeline.mapper.filter_min_tri_angle:g} deg, "
        f"ignore_two_view_tracks {pipeline.triangulation.ignore_two_view_tracks}, focal length and k refined, "
        f"principal point fixed), num_threads 1, every random_seed {SEED}. The reconstruction with most "
        f"registered images is kept (COLMAP made {s['reconstructions']}).",
        "",
        "Deterministic: with these pinned wheels (`scripts/requirements-fixtures.txt`) on one machine a second run "
        "rewrites the same bytes. On another processor the last bits of floating-point results can differ "
        "(SIMD kernels chosen at run time) and so can the model; the figures below are functions of the "
        "committed files only.",
        "",
        "## The model",
        "",
        f"- Images registered: {s['images_registered']} of {s['images_input']}; keypoints per image: "
        + ", ".join(f"{n} {c}" for n, c in sorted(s["keypoints"].items()))
        + ".",
        f"- Camera: `{CAMERA_MODEL}` {w} x {h}, f = {f_:.4f} px, principal point ({cx:g}, {cy:g}) (fixed at the "
        f"centre), k = {k:.6g}. Ground truth at this scale: fx = {s['gt_focal_downscaled_px'][0]:.4f}, "
        f"fy = {s['gt_focal_downscaled_px'][1]:.4f} px, no distortion.",
        f"- Camera centres against the ground truth, after the best similarity: RMS "
        f"{s['centre_rms_after_similarity_to_gt_m'] * 1000:.1f} mm (mean neighbouring baseline "
        f"{s['gt_mean_neighbour_baseline_m']:.3f} m).",
        f"- Points: {s['points3D']}; observations: {s['observations']}; mean track length "
        f"{s['mean_track_length']:.4f}; mean observations per image {s['mean_observations_per_image']:.1f}.",
        "- Track lengths: " + ", ".join(f"{n}: {c}" for n, c in s["track_length_histogram"].items()) + ".",
        f"- Mean reprojection error as COLMAP reports it (mean of the points' ERROR): "
        f"{s['mean_reprojection_error_px']:.6f} px.",
        "",
        "## reference.json: per-point cost and re-optimisation with fixed cameras",
        "",
        "For each point `X` with track `(image i, observation x_i)`: the cost "
        "`sum_i |img_from_cam_i(cam_from_world_i * X) - x_i|^2` in px^2 (distorted pixels; pycolmap's "
        "`Camera.img_from_cam` and the image's `cam_from_world`), at COLMAP's point (`colmap_cost_px2`) and "
        "after `scipy.optimize.least_squares(method='lm', ftol=xtol=gtol=1e-15)` from COLMAP's point with every "
        "camera fixed, residuals from pycolmap and the analytic SIMPLE_RADIAL Jacobian "
        f"(`lm_cost_px2`, `lm_xyz`). Values are the doubles themselves (shortest repr, at most 17 significant digits).",
        "",
        f"- COLMAP's stored ERROR agrees with the mean reprojection error recomputed from the text files to "
        f"{s['max_abs_stored_minus_recomputed_error_px']:.1e} px (largest difference).",
        f"- Cost at COLMAP's point: median {s['colmap_cost_px2']['median']:.6g}, mean {s['colmap_cost_px2']['mean']:.6g}, "
        f"max {s['colmap_cost_px2']['max']:.6g} px^2.",
        f"- Points whose cost LM lowers: {s['points_improved']}; unchanged (bitwise): {s['points_unchanged']}; "
        f"higher: {s['points_worse']}.",
        f"- Relative cost decrease (colmap - lm) / colmap: median {rd['median']:.3g}, mean {rd['mean']:.3g}, "
        f"max {rd['max']:.3g}; absolute decrease: median {s['absolute_cost_decrease_px2']['median']:.3g}, "
        f"max {s['absolute_cost_decrease_px2']['max']:.3g} px^2.",
        f"- At `lm_xyz` a further Gauss-Newton step would lower the cost by at most "
        f"{s['max_gauss_newton_rel_gain_at_lm']:.1e} of itself: the LM points are the fixed-camera optima to rounding. "
        "COLMAP's points are already within the relative decrease above of them, since the last global "
        "bundle adjustment converged.",
        f"- LM displacement over depth in the first image of the track: median "
        f"{s['lm_displacement_over_depth']['median']:.3g}, max {s['lm_displacement_over_depth']['max']:.3g}.",
        "",
        "## Regenerate",
        "",
        "From the repository root, with Fountain-P11 at `../shared/data/fountain-P11` (or `--data DIR`):",
        "",
        "```",
        "python3 -m venv .venv",
        ".venv/bin/pip install -r scripts/requirements-fixtures.txt",
        ".venv/bin/python scripts/fountain_colmap_model.py",
        "```",
        "",
        "It runs single-threaded in about 70 s, most of it in the brute-force matcher; the per-point "
        "oracle takes a few seconds.",
        "",
    ]
    with open(os.path.join(out, "README.md"), "w") as f:
        f.write("\n".join(lines))


if __name__ == "__main__":
    main()
