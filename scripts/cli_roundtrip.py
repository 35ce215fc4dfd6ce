#!/usr/bin/env python3
"""Checks a COLMAP model taken through trilab's CLI and back against pycolmap's reading.

    python scripts/cli_roundtrip.py FIXTURE_TEXT_DIR OUT_DIR

OUT_DIR holds what scripts/io-roundtrip.sh made with `trilab import colmap FIXTURE |
trilab triangulate - --methods l2 --format F`: result.json, model.zip, points.ply,
points.csv. Checked:
- model.zip, read by pycolmap.Reconstruction: one image per fixture image with the same
  name, the same camera model, size and params, the same cam_from_world (1e-12); the
  fixture's point ids; positions equal to result.json's (1e-12 relative) and to the
  fixture's noise-free points (1e-8 relative); each track names the images of the
  fixture's track with the same keypoint coordinates;
- points.ply (plyfile) and points.csv (csv): the positions of result.json.
Exits non-zero, saying what differs, on any mismatch.
"""

import csv
import json
import os
import sys
import tempfile
import zipfile

import numpy as np
import pycolmap
from plyfile import PlyData

failures = []


def check(condition, message):
    if not condition:
        failures.append(message)


def close(a, b, rtol):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return a.shape == b.shape and bool(np.all(np.abs(a - b) <= rtol * np.maximum(np.abs(b), 1e-300)))


def main():
    fixture, out = sys.argv[1], sys.argv[2]
    want = pycolmap.Reconstruction(fixture)
    result = json.load(open(os.path.join(out, "result.json")))["results"][0]
    positions = {p["id"]: p["position"] for p in result["points"] if p["status"] == "ok"}
    check(len(positions) == len(want.points3D), f"{len(positions)} ok points of {len(want.points3D)}")
    with tempfile.TemporaryDirectory() as unzipped:
        with zipfile.ZipFile(os.path.join(out, "model.zip")) as z:
            z.extractall(unzipped)
        got = pycolmap.Reconstruction(unzipped)
    by_name = {image.name: image for image in want.images.values()}
    got_by_id = {}
    for image in got.images.values():
        w = by_name.get(image.name)
        check(w is not None, f"image {image.name} is not in the fixture")
        if w is None:
            continue
        got_by_id[image.image_id] = w
        g_camera, w_camera = got.cameras[image.camera_id], want.cameras[w.camera_id]
        check(g_camera.model == w_camera.model, f"{image.name}: model {g_camera.model.name}")
        check((g_camera.width, g_camera.height) == (w_camera.width, w_camera.height), f"{image.name}: size")
        check(close(g_camera.params, w_camera.params, 1e-12), f"{image.name}: params differ")
        check(close(image.cam_from_world().matrix(), w.cam_from_world().matrix(), 1e-12),
              f"{image.name}: cam_from_world differs")
    check(len(got.images) == len(want.images), f"{len(got.images)} images of {len(want.images)}")
    check(sorted(got.points3D.keys()) == sorted(want.points3D.keys()), "point ids differ")
    for pid, point in got.points3D.items():
        if not want.exists_point3D(pid):
            continue
        truth = want.points3D[pid]
        check(close(point.xyz, positions[str(pid)], 1e-12), f"point {pid}: not result.json's position")
        scale = min(np.linalg.norm(truth.xyz - want.images[e.image_id].projection_center())
                    for e in truth.track.elements)
        check(np.linalg.norm(point.xyz - truth.xyz) <= 1e-8 * scale, f"point {pid}: not the true point")
        got_track = sorted((got_by_id[e.image_id].name, tuple(got.images[e.image_id].points2D[e.point2D_idx].xy))
                           for e in point.track.elements)
        want_track = sorted((want.images[e.image_id].name, tuple(want.images[e.image_id].points2D[e.point2D_idx].xy))
                            for e in truth.track.elements)
        check(got_track == want_track, f"point {pid}: track differs")
    ply = PlyData.read(os.path.join(out, "points.ply"))["vertex"]
    ply_xyz = np.stack([ply["x"], ply["y"], ply["z"]], axis=1)
    ok = [p for p in result["points"] if p["status"] == "ok"]
    check(close(ply_xyz, [p["position"] for p in ok], 0.0), "points.ply positions differ")
    with open(os.path.join(out, "points.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    check(len(rows) == len(result["points"]), f"points.csv has {len(rows)} rows")
    for row, p in zip(rows, result["points"]):
        check(row["id"] == p["id"] and row["method"] == "l2", f"points.csv row {row['id']}")
        check([float(row[k]) for k in "xyz"] == p["position"], f"points.csv {row['id']}: position")
    if failures:
        print(f"cli round trip: {len(failures)} mismatch(es):", file=sys.stderr)
        for f in failures[:20]:
            print(f"  {f}", file=sys.stderr)
        sys.exit(1)
    print(f"cli round trip: {len(got.points3D)} points, import | triangulate l2 | colmap, ply, csv: ok")


if __name__ == "__main__":
    main()
