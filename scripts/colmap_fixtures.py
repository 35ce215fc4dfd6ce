#!/usr/bin/env python3
"""A synthetic COLMAP sparse model written by pycolmap: the oracle of tests/colmap_io.rs.

Run from the repository root:
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/colmap_fixtures.py
It writes tests/fixtures/colmap/synthetic/ (read by tests/colmap_io.rs, no Python needed
there). The output is deterministic: every random draw comes from a seeded generator, and
running it again rewrites the same bytes.

The scene: 5 cameras of different COLMAP models with realistic coefficients, 8 images on a
ring looking at the origin, 200 points in a box around it, each seen in 2 to 6 of the
images where it projects inside the image. Each observation is pycolmap's
Camera.img_from_cam of the true point (noise-free); every image also has a few keypoints
that observe no point (COLMAP's POINT3D_ID -1).

- text/ and binary/: pycolmap's Reconstruction.write_text and write_binary of the scene
  (COLMAP also writes rigs and frames files there; trilab reads only cameras, images and
  points3D).
- expected.json: what pycolmap holds after reading text/ back: cameras (id, model name,
  width, height, params), images (id, name, camera id, cam_from_world quaternion
  [w, x, y, z] and translation, keypoints [x, y] and point3D id or null), points (id, xyz,
  rgb, error, track as [image id, keypoint index]); and `noisy`: per point, its track's
  observations plus seeded Gaussian noise (sigma 0.5 px, in track order) and the L2
  optimum over the point with the cameras fixed: scipy.optimize.least_squares (method
  'lm', xtol = ftol = gtol = 1e-15, residuals pycolmap's img_from_cam of the point in the
  camera minus the noisy pixel) started from the true point, with its cost as the sum of
  squared residuals in px^2.

Pixel coordinates are COLMAP's: (0, 0) is the image corner, the centre of the top-left
pixel is (0.5, 0.5).
"""

import json
import os
import shutil

import numpy as np
import pycolmap
from scipy.optimize import least_squares

OUT = os.path.join("tests", "fixtures", "colmap", "synthetic")
SCENE_SEED = 20260613
NOISE_SEED = 20260614
NOISE_SIGMA_PX = 0.5
POINTS = 200

# (camera id, model, width, height, params in COLMAP's order)
CAMERAS = [
    (1, "SIMPLE_RADIAL", 1600, 1200, [1180.0, 801.2, 598.7, -0.087]),
    (2, "OPENCV", 1280, 720, [812.4, 815.1, 638.7, 361.2, -0.283, 0.092, 0.00121, -0.00083]),
    (3, "OPENCV_FISHEYE", 1920, 1080, [720.3, 721.0, 960.5, 540.2, 0.0341, -0.0127, 0.0021, -0.0004]),
    (4, "PINHOLE", 1280, 720, [1011.5, 1013.25, 641.3, 358.9]),
    (7, "RADIAL", 1024, 768, [870.2, 511.8, 384.3, -0.121, 0.034]),
]
# Image ids are not contiguous on purpose (COLMAP's ids need not be).
IMAGE_IDS = [1, 2, 3, 4, 5, 6, 8, 11]


def look_at(center, target, rng):
    """cam_from_world rotation of a camera at `center` looking at `target` (y down)."""
    z = target - center
    z /= np.linalg.norm(z)
    up = np.array([0.0, 0.0, 1.0]) + 0.05 * rng.standard_normal(3)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.stack([x, y, z])


def project(camera, rigid, xyz):
    r = rigid.rotation.matrix()
    point_in_cam = r @ xyz + rigid.translation
    if point_in_cam[2] <= 0.1:
        return None
    return camera.img_from_cam(point_in_cam)


def build(rng):
    rec = pycolmap.Reconstruction()
    cameras = {}
    for camera_id, model, width, height, params in CAMERAS:
        camera = pycolmap.Camera(
            model=model, width=width, height=height, params=params, camera_id=camera_id
        )
        rec.add_camera_with_trivial_rig(camera)
        cameras[camera_id] = camera
    poses = {}
    image_camera = {}
    for k, image_id in enumerate(IMAGE_IDS):
        angle = 2.0 * np.pi * k / len(IMAGE_IDS)
        center = np.array([7.0 * np.cos(angle), 7.0 * np.sin(angle), 0.8 * np.sin(3 * angle)])
        target = 0.3 * rng.standard_normal(3)
        rotation = look_at(center, target, rng)
        poses[image_id] = pycolmap.Rigid3d(
            pycolmap.Rotation3d(rotation), -rotation @ center
        )
        image_camera[image_id] = CAMERAS[k % len(CAMERAS)][0]

    # Keypoints per image: two unobserved ones first, the observations, one unobserved last.
    keypoints = {i: [] for i in IMAGE_IDS}

    def random_pixel(image_id):
        camera = cameras[image_camera[image_id]]
        return [rng.uniform(0, camera.width), rng.uniform(0, camera.height)]

    for image_id in IMAGE_IDS:
        keypoints[image_id] += [random_pixel(image_id), random_pixel(image_id)]
    points = []
    while len(points) < POINTS:
        xyz = rng.uniform(-2.0, 2.0, 3)
        visible = []
        for image_id in IMAGE_IDS:
            camera = cameras[image_camera[image_id]]
            pixel = project(camera, poses[image_id], xyz)
            if pixel is not None and 0 <= pixel[0] < camera.width and 0 <= pixel[1] < camera.height:
                visible.append((image_id, pixel))
        if len(visible) < 2:
            continue
        length = int(rng.integers(2, min(6, len(visible)) + 1))
        chosen = sorted(rng.choice(len(visible), size=length, replace=False))
        track = []
        for c in chosen:
            image_id, pixel = visible[c]
            track.append((image_id, len(keypoints[image_id])))
            keypoints[image_id].append([float(pixel[0]), float(pixel[1])])
        color = rng.integers(0, 256, 3).astype(np.uint8)
        points.append((xyz, color, track))
    for image_id in IMAGE_IDS:
        keypoints[image_id].append(random_pixel(image_id))

    for image_id in IMAGE_IDS:
        image = pycolmap.Image(
            name=f"frame_{image_id:03d}.png",
            keypoints=np.array(keypoints[image_id], dtype=np.float64),
            camera_id=image_camera[image_id],
            image_id=image_id,
        )
        rec.add_image_with_trivial_frame(image, poses[image_id])
    for xyz, color, elements in points:
        track = pycolmap.Track()
        for image_id, point2d_idx in elements:
            track.add_element(image_id, point2d_idx)
        rec.add_point3D(xyz, track, color)
    rec.update_point_3d_errors()
    return rec


def quaternion_wxyz(rigid):
    x, y, z, w = rigid.rotation.quat
    return [float(w), float(x), float(y), float(z)]


def describe(rec):
    cameras = [
        {
            "camera_id": int(cid),
            "model": cam.model.name,
            "width": int(cam.width),
            "height": int(cam.height),
            "params": [float(p) for p in cam.params],
        }
        for cid, cam in sorted(rec.cameras.items())
    ]
    images = []
    for iid, image in sorted(rec.images.items()):
        pose = image.cam_from_world()
        images.append(
            {
                "image_id": int(iid),
                "name": image.name,
                "camera_id": int(image.camera_id),
                "quaternion_wxyz": quaternion_wxyz(pose),
                "translation": [float(t) for t in pose.translation],
                "points2d": [
                    [
                        [float(p.xy[0]), float(p.xy[1])],
                        int(p.point3D_id) if p.has_point3D() else None,
                    ]
                    for p in image.points2D
                ],
            }
        )
    points = [
        {
            "point3d_id": int(pid),
            "xyz": [float(v) for v in point.xyz],
            "rgb": [int(c) for c in point.color],
            "error": float(point.error),
            "track": [[int(e.image_id), int(e.point2D_idx)] for e in point.track.elements],
        }
        for pid, point in sorted(rec.points3D.items())
    ]
    return cameras, images, points


def noisy_l2(rec, rng):
    """Per point: noisy observations of its track and the L2 optimum with cameras fixed."""
    out = []
    for pid, point in sorted(rec.points3D.items()):
        views = []
        observed = []
        for e in point.track.elements:
            image = rec.images[e.image_id]
            camera = rec.cameras[image.camera_id]
            pose = image.cam_from_world()
            xy = np.array(image.points2D[e.point2D_idx].xy)
            views.append((camera, pose.rotation.matrix(), np.array(pose.translation)))
            observed.append(xy + NOISE_SIGMA_PX * rng.standard_normal(2))

        def residuals(x):
            res = []
            for (camera, r, t), obs in zip(views, observed):
                pixel = camera.img_from_cam(r @ x + t, check_cheirality=False)
                res.extend(np.asarray(pixel) - obs)
            return np.array(res)

        fit = least_squares(
            residuals,
            np.array(point.xyz),
            method="lm",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
        )
        out.append(
            {
                "point3d_id": int(pid),
                "observations": [[float(v) for v in o] for o in observed],
                "l2_xyz": [float(v) for v in fit.x],
                "l2_cost_px2": float(np.sum(fit.fun**2)),
            }
        )
    return out


def main():
    rng = np.random.default_rng(SCENE_SEED)
    rec = build(rng)
    text_dir = os.path.join(OUT, "text")
    binary_dir = os.path.join(OUT, "binary")
    for d in (text_dir, binary_dir):
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
    rec.write_text(text_dir)
    rec.write_binary(binary_dir)

    # What pycolmap holds after reading its own text files back.
    read_back = pycolmap.Reconstruction(text_dir)
    cameras, images, points = describe(read_back)
    expected = {
        "pycolmap": pycolmap.__version__,
        "pixel_convention": "colmap: (0, 0) is the image corner, (0.5, 0.5) the centre of the top-left pixel",
        "noise_seed": NOISE_SEED,
        "noise_sigma_px": NOISE_SIGMA_PX,
        "cameras": cameras,
        "images": images,
        "points": points,
        "noisy": noisy_l2(read_back, np.random.default_rng(NOISE_SEED)),
    }
    with open(os.path.join(OUT, "expected.json"), "w") as f:
        json.dump(expected, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
