#!/usr/bin/env python3
"""Side-by-side timing: OpenCV's triangulatePoints (DLT) and correctMatches (Hartley-Sturm
L2 correction) on one million two-view points, against trilab's criterion figures.

The points are built like trilab's batch benchmark (benches/triangulation.rs): cameras on a
ring of radius 20 at height 2 looking at the origin (f = 800 px, principal point
(640, 360)), points uniform in [-3, 3]^3, pixel noise uniform in [-1, 1] px. OpenCV takes
one camera pair for the whole batch (its API), so the pair is cameras 0 and 5 of the ring.

trilab's numbers are read from target/criterion (run `cargo bench --bench triangulation`
first); missing ones are reported as such. `--json PATH` also writes the measurements (for
scripts/benchmarks-page.py). Requires: pip install opencv-python-headless numpy
Usage: python3 scripts/bench_opencv.py [--points N] [--criterion target/criterion] [--json PATH]
"""

import argparse
import datetime
import json
import os
import pathlib
import time

import cv2
import numpy as np


def look_at(center, target, up):
    z = target - center
    z /= np.linalg.norm(z)
    down = -(up - z * up.dot(z))
    y = down / np.linalg.norm(down)
    x = np.cross(y, z)
    rotation = np.stack([x, y, z])
    return rotation, -rotation @ center


def ring_camera(i):
    angle = i * 2.0 * np.pi / 64.0
    center = np.array([-20.0 * np.cos(angle), 20.0 * np.sin(angle), 2.0])
    return look_at(center, np.zeros(3), np.array([0.0, 0.0, 1.0]))


def project(k, rotation, translation, points):
    cam = points @ rotation.T + translation
    pix = cam @ k.T
    return pix[:, :2] / pix[:, 2:3]


def best_of(runs, f):
    best = float("inf")
    for _ in range(runs):
        start = time.perf_counter()
        f()
        best = min(best, time.perf_counter() - start)
    return best


def criterion_ns(root, group, bench):
    path = root / group / bench / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--correct-points", type=int, default=None,
                        help="time correctMatches on the first N points only (it is slow)")
    parser.add_argument("--criterion", type=pathlib.Path, default=pathlib.Path("target/criterion"))
    parser.add_argument("--json", type=pathlib.Path, default=None,
                        help="also write the measurements to this file")
    args = parser.parse_args()
    cv2.setNumThreads(1)
    load = os.getloadavg()
    started = datetime.datetime.now(datetime.timezone.utc)

    rng = np.random.default_rng(0xBA7C)
    k = np.array([[800.0, 0.0, 640.0], [0.0, 800.0, 360.0], [0.0, 0.0, 1.0]])
    (r0, t0), (r1, t1) = ring_camera(0), ring_camera(5)
    points = rng.uniform(-3.0, 3.0, size=(args.points, 3))
    noise = lambda: rng.uniform(-1.0, 1.0, size=(args.points, 2))
    u0 = project(k, r0, t0, points) + noise()
    u1 = project(k, r1, t1, points) + noise()
    p0 = k @ np.hstack([r0, t0[:, None]])
    p1 = k @ np.hstack([r1, t1[:, None]])
    r01 = r1 @ r0.T
    t01 = t1 - r01 @ t0
    tx = np.array([[0, -t01[2], t01[1]], [t01[2], 0, -t01[0]], [-t01[1], t01[0], 0]])
    e = tx @ r01
    k_inv = np.linalg.inv(k)
    f = k_inv.T @ e @ k_inv  # u1^T F u0 = 0
    a0 = np.ascontiguousarray(u0.T)
    a1 = np.ascontiguousarray(u1.T)
    m = args.correct_points or args.points
    c0 = np.ascontiguousarray(u0[:m].reshape(1, -1, 2))
    c1 = np.ascontiguousarray(u1[:m].reshape(1, -1, 2))

    def triangulate():
        x = cv2.triangulatePoints(p0, p1, a0, a1)
        return (x[:3] / x[3]).T

    x = triangulate()
    error = np.median(np.linalg.norm(x - points, axis=1))
    t_tri = best_of(args.runs, triangulate)
    t_cor = best_of(args.runs, lambda: cv2.correctMatches(f, c0, c1))
    n = args.points
    print(f"OpenCV {cv2.__version__}, {n} points, one thread (cv2.setNumThreads(1))")
    print(f"  triangulatePoints: {t_tri * 1e3:9.1f} ms  {t_tri / n * 1e9:7.1f} ns/point"
          f"  (median 3D error {error:.3g})")
    t_cor = t_cor * n / m  # per-point cost scaled to the whole batch
    print(f"  correctMatches:    {t_cor * 1e3:9.1f} ms  {t_cor / n * 1e9:7.1f} ns/point"
          f"  (corrected pixels only, no 3D point; timed on {m} points)")

    group = "two_view_ns_per_point"
    rows = [
        ("triangulatePoints", t_tri, "midpoint", criterion_ns(args.criterion, group, "midpoint")),
        ("triangulatePoints", t_tri, "dlt", criterion_ns(args.criterion, group, "dlt")),
        ("correctMatches", t_cor, "l2", criterion_ns(args.criterion, group, "l2")),
        ("correctMatches", t_cor, "lindstrom", criterion_ns(args.criterion, group, "lindstrom")),
    ]
    print("ratios (OpenCV time / trilab time, single thread, per point):")
    for cv_name, cv_time, method, ns in rows:
        if ns is None:
            print(f"  {cv_name} / trilab {method}: no criterion figure (method not benchmarked)")
        else:
            print(f"  {cv_name} / trilab {method}: {cv_time / n * 1e9 / ns:6.1f}x"
                  f"  (trilab {ns:.1f} ns/point)")
    batch = criterion_ns(args.criterion, "batch_million_two_view_midpoint", "triangulate_positions")
    if batch is not None:
        print(f"  triangulatePoints (1 thread) / trilab batch positions ({os.cpu_count()} cores,"
              f" 1M points): {t_tri / (batch * 1e-9):6.1f}x  (trilab {batch * 1e-6:.1f} ms)")

    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({
            "tool": "scripts/bench_opencv.py",
            "opencv_version": cv2.__version__,
            "numpy_version": np.__version__,
            "measured_at": started.isoformat(timespec="seconds"),
            "load_average": load,
            "threads": 1,
            "points": n,
            "correct_points": m,
            "runs": args.runs,
            "triangulatePoints_ns_per_point": t_tri / n * 1e9,
            "correctMatches_ns_per_point": t_cor / n * 1e9,
            "triangulatePoints_median_3d_error": float(error),
        }, indent=2) + "\n")


if __name__ == "__main__":
    main()
