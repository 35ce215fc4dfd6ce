#!/usr/bin/env python3
"""pycolmap's bundle adjuster as a second reference for trilab's `sfm::bundle_adjustment::adjust`.

Run from the repository root:
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/ba_pycolmap_fixtures.py
It reads the problems of tests/fixtures/bundle-adjustment/problems.json (written by
scripts/ba_fixtures.py: the cameras, the start, the observations, the loss and whether the
intrinsics are free) and writes tests/fixtures/bundle-adjustment/pycolmap.json, read by
tests/bundle_adjustment_pycolmap.rs (no Python needed there). The output is deterministic:
Ceres runs on one thread, and running the script again rewrites the same file.

Each problem becomes a pycolmap Reconstruction: camera j is a PINHOLE camera (fx, fy, cx,
cy as in the file, camera_id j + 1, its own trivial rig), image j + 1 sees it from the
file's cam_from_world pose (rotation and translation t), the observations of camera j are
the image's points2D and each point is a point3D with its track. COLMAP keeps a rotation as
a unit quaternion, and the file's rotations are orthonormal only to their 12 significant
digits: each is projected onto SO(3) first, and the rotations COLMAP starts from (read back
once the adjuster has normalised its quaternions) are written to the fixture, so that the
Rust test starts trilab from exactly them (the start costs then agree to rounding; with
the file's rotations they differ by up to 1.1e-11 relative, and the minima by up to
2.3e-11, against 2e-14 on the same rotations). COLMAP's
projection of a PINHOLE camera is trilab's, `u = fx x / z + cx`, `v = fy y / z + cy`, on
the same pixel coordinates (no offset is added on either side), so both see the same
errors e.

The adjuster is pycolmap's default Ceres one (`create_default_bundle_adjuster`:
Levenberg-Marquardt, dense Schur complement for these sizes) with:
- the loss: Ceres applies a loss to the squared norm of each residual block, and COLMAP
  makes each observation's 2-vector e one block, so rho acts on s = |e|^2 as in trilab.
  Ceres's HuberLoss(c) is rho(s) = s for s <= c^2, 2 c sqrt(s) - c^2 beyond, and
  CauchyLoss(c) is rho(s) = c^2 ln(1 + s / c^2): trilab's `src/sfm/bundle_adjustment/loss.rs`
  with COLMAP's `loss_function_scale` = trilab's `loss_scale_px` (Ceres's
  internal/ceres/loss_function.cc). Ceres minimises 1/2 sum rho(s); the factor does not
  move the minimum, and the cost written here is trilab's sum rho(s) (no 1/2), recomputed
  with numpy from the refined reconstruction. Ceres's own start and final costs, doubled,
  are checked against it to 1e-12, which checks the losses and the factor on every problem;
- the intrinsics constant unless the problem frees them; then COLMAP refines the focal
  lengths and the principal point of every camera (`refine_focal_length`,
  `refine_principal_point`; a PINHOLE camera has no extra parameters), which is trilab's
  `IntrinsicsRefinement::All(RefinedIntrinsics::ALL)`;
- Ceres's function, gradient and parameter tolerances at 1e-15 and up to 2000 iterations.

Gauge. The reprojection errors do not change under a similarity of the world, 7 degrees
of freedom. trilab holds camera 0's pose and the distance |c1 - c0| fixed. Here camera 0's
pose is held constant in the BundleAdjustmentConfig and COLMAP's TWO_CAMS_FROM_WORLD gauge
adds one constraint on camera 1: it holds one coordinate of camera 1's translation t1
constant (the axis on which camera 1's centre, seen from camera 0, is farthest). With
camera 0 fixed, the only similarity left is a scaling s about c0, which moves that
coordinate by (s - 1) (R1 (c1 - c0))_k; the script checks that this factor is far from 0,
so the constraint fixes the scale. Both gauges are slices that meet each orbit of the
similarities once, and the cost is constant along an orbit, so the minimum cost is the same
in both: the final costs are comparable although the refined cameras differ by a scaling
about c0.

The script also checks that the gauge is what is described: camera 0's pose and the
held coordinate of t1 come back unchanged, and Ceres's count of free parameters is
trilab's (5 for camera 1, 6 for every other camera but 0, 4 intrinsics per camera when
free, 3 per point). Every observation ends in front of its camera (COLMAP zeroes the
residual of a point behind a camera; none occurs).

Written per problem: the start rotations, pycolmap's start and final costs in trilab's
units, Ceres's iterations and termination; a problem COLMAP could not express would be
written as its name and `skipped` with the reason (none is: pinhole cameras, the three
losses and free focal lengths and principal points all exist in COLMAP).
"""

import json
import pathlib

import numpy as np
import pycolmap

# The robust loss of trilab's cost, as the scipy reference computes it.
from ba_fixtures import loss

PROBLEMS = pathlib.Path("tests/fixtures/bundle-adjustment/problems.json")
OUT = pathlib.Path("tests/fixtures/bundle-adjustment/pycolmap.json")
TOLERANCE = 1e-15
MAX_ITERATIONS = 2000
LOSSES = {
    "squared": pycolmap.LossFunctionType.TRIVIAL,
    "huber": pycolmap.LossFunctionType.HUBER,
    "cauchy": pycolmap.LossFunctionType.CAUCHY,
}


def nearest_rotation(m):
    u, _, vt = np.linalg.svd(np.asarray(m))
    r = u @ vt
    if np.linalg.det(r) < 0:
        r = u @ np.diag([1.0, 1.0, -1.0]) @ vt
    return r


def build(problem):
    """The Reconstruction of a problem, and per observation its image id and point2D index."""
    reconstruction = pycolmap.Reconstruction()
    observations = problem["observations"]
    per_camera = [[] for _ in problem["cameras"]]
    where = []
    for camera, _, u, v in observations:
        where.append((camera + 1, len(per_camera[camera])))
        per_camera[camera].append([u, v])
    for j, c in enumerate(problem["cameras"]):
        camera = pycolmap.Camera(
            model="PINHOLE",
            width=problem["width"],
            height=problem["height"],
            params=c["params"],
            camera_id=j + 1,
        )
        reconstruction.add_camera_with_trivial_rig(camera)
        image = pycolmap.Image(
            name=f"camera-{j}",
            keypoints=np.array(per_camera[j], dtype=float).reshape(-1, 2),
            camera_id=j + 1,
            image_id=j + 1,
        )
        pose = pycolmap.Rigid3d(
            pycolmap.Rotation3d(nearest_rotation(c["rotation"])), np.array(c["translation"])
        )
        reconstruction.add_image_with_trivial_frame(image, pose)
    tracks = [pycolmap.Track() for _ in problem["points"]]
    for (image_id, index), (_, point, _, _) in zip(where, observations):
        tracks[point].add_element(image_id, index)
    point_ids = [
        reconstruction.add_point3D(np.array(x, dtype=float), track)
        for x, track in zip(problem["points"], tracks)
    ]
    return reconstruction, where, point_ids


def cost(problem, reconstruction, point_ids):
    """trilab's cost, sum rho(|e|^2), of the reconstruction; and the smallest depth."""
    cameras = []
    for j in range(len(problem["cameras"])):
        image = reconstruction.image(j + 1)
        pose = image.cam_from_world()
        params = reconstruction.camera(j + 1).params
        cameras.append((pose.rotation.matrix(), pose.translation, params))
    points = np.array([reconstruction.point3D(i).xyz for i in point_ids])
    obs = np.array(problem["observations"])
    cam, pt = obs[:, 0].astype(int), obs[:, 1].astype(int)
    rotations = np.array([c[0] for c in cameras])
    translations = np.array([c[1] for c in cameras])
    k = np.array([c[2] for c in cameras])
    p = np.einsum("nij,nj->ni", rotations[cam], points[pt]) + translations[cam]
    u = k[cam, 0] * p[:, 0] / p[:, 2] + k[cam, 2]
    v = k[cam, 1] * p[:, 1] / p[:, 2] + k[cam, 3]
    s = (u - obs[:, 2]) ** 2 + (v - obs[:, 3]) ** 2
    return float(np.sum(loss(problem["loss"], problem["loss_scale_px"], s))), float(np.min(p[:, 2]))


def adjust(problem):
    reconstruction, _, point_ids = build(problem)
    m = len(problem["cameras"])
    refine = problem["refine_intrinsics"]
    options = pycolmap.BundleAdjustmentOptions()
    options.refine_focal_length = refine
    options.refine_principal_point = refine
    options.refine_extra_params = False
    options.print_summary = False
    options.ceres.loss_function_type = LOSSES[problem["loss"]]
    options.ceres.loss_function_scale = problem["loss_scale_px"]
    solver = options.ceres.solver_options
    solver.function_tolerance = TOLERANCE
    solver.gradient_tolerance = TOLERANCE
    solver.parameter_tolerance = TOLERANCE
    solver.max_num_iterations = MAX_ITERATIONS
    solver.num_threads = 1
    config = pycolmap.BundleAdjustmentConfig()
    for j in range(m):
        config.add_image(j + 1)
    config.set_constant_rig_from_world_pose(reconstruction.image(1).frame_id)
    config.fix_gauge(pycolmap.BundleAdjustmentGauge.TWO_CAMS_FROM_WORLD)

    # The scale gauge: the coordinate of t1 that COLMAP holds, and its sensitivity to a
    # scaling about c0 relative to the baseline.
    pose0 = reconstruction.image(1).cam_from_world()
    pose1 = reconstruction.image(2).cam_from_world()
    baseline = (pose0 * pose1.inverse()).translation
    axis = int(np.argmax(np.abs(baseline)))
    c0, c1 = reconstruction.image(1).projection_center(), reconstruction.image(2).projection_center()
    sensitivity = abs((pose1.rotation.matrix() @ (c1 - c0))[axis]) / np.linalg.norm(c1 - c0)
    assert sensitivity > 0.1, f"{problem['name']}: t1[{axis}] hardly fixes the scale ({sensitivity})"

    adjuster = pycolmap.create_default_bundle_adjuster(options, config, reconstruction)
    # Building the adjuster normalises each quaternion (in the last bits): the start is what
    # it leaves, read back after construction.
    start_rotations = [reconstruction.image(j + 1).cam_from_world().rotation.matrix() for j in range(m)]
    start_pose0 = reconstruction.image(1).cam_from_world().matrix()
    start_t1 = np.array(reconstruction.image(2).cam_from_world().translation)
    initial_cost, _ = cost(problem, reconstruction, point_ids)
    summary = adjuster.solve()
    ceres = summary.ceres_summary
    final_cost, min_depth = cost(problem, reconstruction, point_ids)
    name = problem["name"]
    assert min_depth > 0, f"{name}: a point ends behind a camera ({min_depth})"
    assert np.array_equal(reconstruction.image(1).cam_from_world().matrix(), start_pose0), name
    assert reconstruction.image(2).cam_from_world().translation[axis] == start_t1[axis], name
    # trilab's free parameters: camera 1 has 5, every other camera but 0 has 6, 4 intrinsics
    # per camera when free, 3 per point.
    free = 5 + 6 * (m - 2) + (4 * m if refine else 0) + 3 * len(point_ids)
    assert ceres.num_effective_parameters_reduced == free, (name, ceres.num_effective_parameters_reduced, free)
    assert abs(2 * ceres.initial_cost - initial_cost) <= 1e-12 * initial_cost, name
    assert abs(2 * ceres.final_cost - final_cost) <= 1e-12 * final_cost, (
        f"{name}: Ceres reports {2 * ceres.final_cost}, recomputed {final_cost}"
    )
    iterations = ceres.num_successful_steps + ceres.num_unsuccessful_steps
    termination = str(ceres.termination_type).split(".")[-1]
    print(
        f"{name}: {initial_cost:.12g} (scipy's start {problem['initial_cost']:.12g}) -> {final_cost:.15g}, "
        f"scipy {problem['final_cost']:.15g} (relative {(final_cost - problem['final_cost']) / problem['final_cost']:.2e}), "
        f"{iterations} iterations, {termination}: {ceres.message}"
    )
    return {
        "name": name,
        "loss": problem["loss"],
        "refine_intrinsics": refine,
        "rotations": [r.tolist() for r in start_rotations],
        "initial_cost": initial_cost,
        "final_cost": final_cost,
        "ceres_iterations": int(iterations),
        "ceres_termination": termination,
        "gauge_translation_axis": axis,
    }


def main():
    problems = json.loads(PROBLEMS.read_text())["problems"]
    results = [adjust(p) for p in problems]
    OUT.write_text(
        json.dumps(
            {"pycolmap": pycolmap.__version__, "ceres": pycolmap.__ceres_version__, "problems": results},
            indent=None,
            separators=(",", ":"),
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
