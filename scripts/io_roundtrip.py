#!/usr/bin/env python3
"""Checks what examples/io_export.rs wrote against the model pycolmap reads from a fixture.

    python scripts/io_roundtrip.py FIXTURE_TEXT_DIR OUT_DIR

- OUT_DIR/model.zip, unzipped, read by pycolmap.Reconstruction: the same cameras (model,
  size, params), images (name, camera, cam_from_world), point ids, positions (1e-12
  relative) and tracks as the fixture; OUT_DIR/text/ the same.
- OUT_DIR/points.ply and points_ascii.ply, read by plyfile: one vertex per point, x y z
  and error equal to the fixture's.
- OUT_DIR/points.csv, read by Python's csv module: the header and one row per point.
Exits non-zero, saying what differs, on any mismatch.
"""

import csv
import os
import sys
import tempfile
import zipfile

import numpy as np
import pycolmap
from plyfile import PlyData

RTOL = 1e-12
failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


def close(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= RTOL * np.maximum(np.abs(b), 1e-300)))


def compare_reconstructions(label, got, want):
    check(sorted(got.cameras.keys()) == sorted(want.cameras.keys()), f"{label}: camera ids differ")
    for cid, w in want.cameras.items():
        g = got.cameras[cid] if got.exists_camera(cid) else None
        if g is None:
            continue
        check(g.model == w.model, f"{label}: camera {cid} model {g.model.name} != {w.model.name}")
        check((g.width, g.height) == (w.width, w.height), f"{label}: camera {cid} size differs")
        check(close(g.params, w.params), f"{label}: camera {cid} params differ")
    check(sorted(got.images.keys()) == sorted(want.images.keys()), f"{label}: image ids differ")
    for iid, w in want.images.items():
        g = got.images[iid] if got.exists_image(iid) else None
        if g is None:
            continue
        check(g.name == w.name, f"{label}: image {iid} name {g.name!r} != {w.name!r}")
        check(g.camera_id == w.camera_id, f"{label}: image {iid} camera differs")
        gp, wp = g.cam_from_world(), w.cam_from_world()
        check(close(gp.rotation.quat, wp.rotation.quat), f"{label}: image {iid} rotation differs")
        check(close(gp.translation, wp.translation), f"{label}: image {iid} translation differs")
        check(g.num_points2D() == w.num_points2D(), f"{label}: image {iid} keypoint count differs")
        check(
            close([p.xy for p in g.points2D], [p.xy for p in w.points2D]),
            f"{label}: image {iid} keypoints differ",
        )
    check(sorted(got.points3D.keys()) == sorted(want.points3D.keys()), f"{label}: point ids differ")
    for pid, w in want.points3D.items():
        g = got.points3D[pid] if got.exists_point3D(pid) else None
        if g is None:
            continue
        check(close(g.xyz, w.xyz), f"{label}: point {pid} position differs")
        check(list(g.color) == list(w.color), f"{label}: point {pid} colour differs")
        track = lambda p: [(e.image_id, e.point2D_idx) for e in p.track.elements]
        check(track(g) == track(w), f"{label}: point {pid} track differs")


def compare_ply(path, want):
    ply = PlyData.read(path)
    v = ply["vertex"].data
    ids = sorted(want.points3D.keys())
    check(len(v) == len(ids), f"{path}: {len(v)} vertices, want {len(ids)}")
    check(
        any("excluded" in c for c in ply.comments),
        f"{path}: no comment saying how many points were excluded",
    )
    if len(v) != len(ids):
        return
    xyz = np.stack([v["x"], v["y"], v["z"]], axis=1)
    check(close(xyz, [want.points3D[i].xyz for i in ids]), f"{path}: positions differ")
    check(close(v["error"], [want.points3D[i].error for i in ids]), f"{path}: errors differ")


def compare_csv(path, want):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header = "id,method,x,y,z,status,parallax_deg,mean_reprojection_error_px".split(",")
    check(rows[:1] == [header], f"{path}: header {rows[:1]}")
    body = rows[1:]
    check(len(body) == len(want.points3D), f"{path}: {len(body)} rows, want {len(want.points3D)}")
    for row in body:
        check(len(row) == len(header), f"{path}: row {row} has {len(row)} fields")
        if len(row) != len(header):
            continue
        pid = int(row[0])
        w = want.points3D[pid] if want.exists_point3D(pid) else None
        check(w is not None, f"{path}: row for unknown point {pid}")
        if w is None:
            continue
        check(row[1] == "colmap" and row[5] == "ok", f"{path}: point {pid} method or status")
        check(close([float(x) for x in row[2:5]], w.xyz), f"{path}: point {pid} position differs")
        check(row[6] == "", f"{path}: point {pid} parallax should be empty")
        check(close(float(row[7]), w.error), f"{path}: point {pid} error differs")


def main():
    fixture, out = sys.argv[1], sys.argv[2]
    want = pycolmap.Reconstruction(fixture)
    with tempfile.TemporaryDirectory() as unzipped:
        with zipfile.ZipFile(os.path.join(out, "model.zip")) as z:
            names = sorted(z.namelist())
            check(names == ["cameras.txt", "images.txt", "points3D.txt"], f"model.zip holds {names}")
            z.extractall(unzipped)
        compare_reconstructions("model.zip", pycolmap.Reconstruction(unzipped), want)
    compare_reconstructions("text/", pycolmap.Reconstruction(os.path.join(out, "text")), want)
    compare_ply(os.path.join(out, "points.ply"), want)
    compare_ply(os.path.join(out, "points_ascii.ply"), want)
    compare_csv(os.path.join(out, "points.csv"), want)
    if failures:
        print(f"io round trip: {len(failures)} mismatch(es):", file=sys.stderr)
        for f in failures:
            print(f"  {f}", file=sys.stderr)
        sys.exit(1)
    print(f"io round trip: {len(want.points3D)} points through zip, text, 2 PLY and CSV: ok")


if __name__ == "__main__":
    main()
