#!/usr/bin/env python3
"""Independent references for trilab's camera models (src/geometry/camera_model/).

Run from the repository root:
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/camera_model_fixtures.py
It writes tests/fixtures/camera_models/*.json, read by tests/camera_models.rs (no Python
needed there). The output is deterministic: running it again rewrites the same files.

One file per model, each with realistic coefficients and a grid of pixels over the whole
image (corners and borders included):
- colmap_<MODEL>.json: pycolmap's Camera.cam_from_img on the grid (the oracle's ray, as a
  normalised point (x, y) with z = 1) and Camera.img_from_cam of that ray (the oracle's
  exact pixel of its own ray).
- opencv_<n>.json: the OpenCV `distortion` form with n = 4, 5, 8 or 12 coefficients,
  cv2.undistortPoints on the grid (1000 fixed-point iterations, criteria COUNT only) and
  cv2.projectPoints of those rays.
- opencv_fisheye.json: cv2.fisheye.undistortPoints / cv2.fisheye.projectPoints for the
  OPENCV_FISHEYE parameters.
- rotations.json: pycolmap's Rotation3d (quaternion, Hamilton) and cv2.Rodrigues (rotation
  vector) matrices.

Both oracles stop their undistortion iteration early (COLMAP once a Newton step is below
1e-5 in normalised units; OpenCV's fixed-point iteration converges linearly), so their
cam_from_img is only accurate to about 1e-8 px in the image. Each record therefore keeps
the pair (ray, pixel = the oracle's own projection of that ray): the pixel is exactly the
oracle's image of the ray, to rounding, so an unprojection of that pixel can be held to
the ray at 1e-12; `grid_residual_px` records how far the oracle's own round trip is from
the grid pixel.

Conventions: pixel coordinates are those of the parameters (COLMAP's (0, 0) is the image
corner, the centre of the top-left pixel is (0.5, 0.5)); the models do not shift them.
"""

import json
import os

import cv2
import numpy as np
import pycolmap

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUTPUT = os.path.join(ROOT, "tests", "fixtures", "camera_models")
GRID = (21, 16)
SEED = 20260617

# COLMAP models, COLMAP parameter order (src/colmap/sensor/models.h), realistic values.
# The fisheye grids stay inside 90 degrees off axis: both oracles lift to z = 1.
COLMAP_MODELS = [
    ("SIMPLE_PINHOLE", 1920, 1080, [1450.0, 960.0, 540.0]),
    ("PINHOLE", 1280, 720, [1011.5, 1013.25, 641.3, 358.9]),
    ("SIMPLE_RADIAL", 1600, 1200, [1180.0, 801.2, 598.7, -0.087]),
    ("RADIAL", 1280, 960, [980.0, 642.5, 478.0, -0.121, 0.034]),
    ("OPENCV", 1280, 720, [812.4, 815.1, 638.7, 361.2, -0.283, 0.092, 0.00121, -0.00083]),
    (
        "FULL_OPENCV",
        1920,
        1080,
        [1105.0, 1107.3, 962.1, 538.4, -0.21, 0.061, 0.00092, -0.00061, -0.0062, 0.044, 0.0081, -0.0012],
    ),
    ("OPENCV_FISHEYE", 1280, 960, [610.0, 611.5, 640.3, 481.1, 0.062, -0.0148, 0.0021, -0.00041]),
    ("SIMPLE_RADIAL_FISHEYE", 1280, 960, [640.0, 639.4, 480.6, 0.031]),
    ("RADIAL_FISHEYE", 1280, 960, [655.0, 641.0, 479.2, 0.041, -0.0062]),
    (
        "THIN_PRISM_FISHEYE",
        1280,
        960,
        [630.0, 631.2, 639.1, 480.7, 0.052, -0.0098, 0.00081, -0.00052, 0.0019, -0.00031, 0.00061, -0.00042],
    ),
]

# OpenCV's distortion vector: k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4]]].
OPENCV_INTRINSICS = (1280, 720, 812.4, 815.1, 638.7, 361.2)
OPENCV_DISTORTIONS = {
    4: [-0.283, 0.092, 0.00121, -0.00083],
    5: [-0.26, 0.081, 0.00121, -0.00083, -0.0092],
    8: [0.217, 0.0105, 0.00098, -0.00071, 0.0011, 0.5, 0.06, 0.004],
    12: [0.217, 0.0105, 0.00098, -0.00071, 0.0011, 0.5, 0.06, 0.004, 0.0012, -0.0004, -0.0009, 0.0003],
}


def grid(width, height):
    u = np.linspace(0.0, width, GRID[0])
    v = np.linspace(0.0, height, GRID[1])
    return np.stack(np.meshgrid(u, v), axis=-1).reshape(-1, 2)


def rows(array):
    return [[float(x) for x in row] for row in np.asarray(array).reshape(len(array), -1)]


def write(name, record):
    path = os.path.join(OUTPUT, name)
    with open(path, "w") as f:
        json.dump(record, f, indent=None, separators=(",", ":"))
        f.write("\n")
    print(f"{name}: {len(record.get('grid_pixels', []))} points")


def colmap_fixture(model, width, height, params):
    camera = pycolmap.Camera(model=model, width=width, height=height, params=params)
    pixels = grid(width, height)
    rays = camera.cam_from_img(pixels)
    oracle_pixels = camera.img_from_cam(np.hstack([rays, np.ones((len(rays), 1))]))
    assert np.all(np.isfinite(rays)) and np.all(np.isfinite(oracle_pixels)), model
    residual = np.linalg.norm(oracle_pixels - pixels, axis=1)
    write(
        f"colmap_{model}.json",
        {
            "oracle": f"pycolmap {pycolmap.__version__}: Camera.cam_from_img, Camera.img_from_cam",
            "model": model,
            "width": width,
            "height": height,
            "params": params,
            "grid_pixels": rows(pixels),
            "oracle_rays": rows(rays),
            "oracle_pixels": rows(oracle_pixels),
            "grid_residual_px": float(residual.max()),
        },
    )


def camera_matrix(fx, fy, cx, cy):
    return np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]])


def opencv_fixture(count, coefficients):
    width, height, fx, fy, cx, cy = OPENCV_INTRINSICS
    k = camera_matrix(fx, fy, cx, cy)
    d = np.array(coefficients, dtype=np.float64)
    pixels = grid(width, height)
    criteria = (cv2.TERM_CRITERIA_COUNT, 1000, 0.0)
    rays = cv2.undistortPoints(pixels.reshape(-1, 1, 2), k, d, criteria=criteria).reshape(-1, 2)
    points = np.hstack([rays, np.ones((len(rays), 1))])
    zero = np.zeros(3)
    oracle_pixels, _ = cv2.projectPoints(points, zero, zero, k, d)
    oracle_pixels = oracle_pixels.reshape(-1, 2)
    residual = np.linalg.norm(oracle_pixels - pixels, axis=1)
    write(
        f"opencv_{count}.json",
        {
            "oracle": f"opencv {cv2.__version__}: undistortPoints (1000 iterations), projectPoints",
            "width": width,
            "height": height,
            "intrinsics": {"fx": fx, "fy": fy, "cx": cx, "cy": cy},
            "distortion": coefficients,
            "grid_pixels": rows(pixels),
            "oracle_rays": rows(rays),
            "oracle_pixels": rows(oracle_pixels),
            "grid_residual_px": float(residual.max()),
        },
    )


def opencv_fisheye_fixture():
    model, width, height, params = next(m for m in COLMAP_MODELS if m[0] == "OPENCV_FISHEYE")
    fx, fy, cx, cy = params[:4]
    k = camera_matrix(fx, fy, cx, cy)
    d = np.array(params[4:], dtype=np.float64)
    pixels = grid(width, height)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-15)
    rays = cv2.fisheye.undistortPoints(pixels.reshape(-1, 1, 2), k, d, criteria=criteria).reshape(-1, 2)
    points = np.hstack([rays, np.ones((len(rays), 1))]).reshape(-1, 1, 3)
    zero = np.zeros(3)
    oracle_pixels, _ = cv2.fisheye.projectPoints(points, zero, zero, k, d)
    oracle_pixels = oracle_pixels.reshape(-1, 2)
    residual = np.linalg.norm(oracle_pixels - pixels, axis=1)
    write(
        "opencv_fisheye.json",
        {
            "oracle": f"opencv {cv2.__version__}: fisheye.undistortPoints, fisheye.projectPoints",
            "model": model,
            "width": width,
            "height": height,
            "params": params,
            "grid_pixels": rows(pixels),
            "oracle_rays": rows(rays),
            "oracle_pixels": rows(oracle_pixels),
            "grid_residual_px": float(residual.max()),
        },
    )


def rotations_fixture():
    rng = np.random.default_rng(SEED)
    quaternions = []
    for _ in range(24):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, x, y, z = q
        matrix = pycolmap.Rotation3d(np.array([x, y, z, w])).matrix()
        quaternions.append({"wxyz": [float(c) for c in q], "matrix": rows(matrix)})
    vectors = []
    for scale in [1e-9, 1e-4, 0.3, 1.0, 2.5, 3.1, 3.14159, 5.0]:
        for _ in range(3):
            axis = rng.normal(size=3)
            rvec = axis / np.linalg.norm(axis) * scale
            matrix, _ = cv2.Rodrigues(rvec.reshape(3, 1))
            vectors.append({"rvec": [float(c) for c in rvec], "matrix": rows(matrix)})
    write(
        "rotations.json",
        {
            "oracle": f"pycolmap {pycolmap.__version__} Rotation3d (xyzw), opencv {cv2.__version__} Rodrigues",
            "quaternions": quaternions,
            "rotation_vectors": vectors,
        },
    )


def main():
    os.makedirs(OUTPUT, exist_ok=True)
    for model, width, height, params in COLMAP_MODELS:
        colmap_fixture(model, width, height, params)
    for count, coefficients in OPENCV_DISTORTIONS.items():
        opencv_fixture(count, coefficients)
    opencv_fisheye_fixture()
    rotations_fixture()


if __name__ == "__main__":
    main()
