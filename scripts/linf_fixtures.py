#!/usr/bin/env python3
"""Independent global L-infinity references for trilab's `linf` method.

Run from the repository root:
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/linf_fixtures.py
It writes tests/fixtures/linf/scenes.json, read by tests/linf_fixtures.rs (no Python
needed there). The output is deterministic: running it again rewrites the same file.

Each scene: 2 to 10 pinhole cameras (focal lengths, principal point 320 x 240, a rotation
vector, a centre) around a point, with Gaussian pixel noise of 0.1 to 10 px; in about one
scene in six one camera sees the point 75 to 88 degrees off its optical axis (near its
principal plane, pixels far outside the image). Inputs are rounded before the reference
is computed, so the reference is exact for the numbers in the file.

The reference minimum of max_i |pi(P_i X) - u_i| over points in front of every camera is
found by plain bisection on the level g: at each level the second-order-cone program
    min s  subject to  |(a_i . X~, c_i . X~)| / g <= e_i . X~ + s w_i  for every view,
                       |X - X0| <= 1e3 r
(a_i = P_i1 - u_i P_i3, c_i = P_i2 - v_i P_i3, e_i = P_i3, X~ = (X, 1), X0 the best
point so far (first the true point), w_i its depth in view i, r the true point's distance
to the nearest centre) is solved by Clarabel (tolerances
1e-11). A negative s gives a point whose largest error (evaluated directly) is the new
upper bound; a positive dual objective (above 1e-6 when Clarabel reports reduced
accuracy) makes the level a lower bound. The bisection stops
when upper - lower <= 1e-9 upper, or when a level is undecided (recorded as the gap).
`value` is the upper bound (the largest error at a point), `lower` the lower bound.
"""

import json
import math

import clarabel
import numpy as np
from scipy import sparse

SCENES = 1000
TOLERANCE = 1e-9
rng = np.random.default_rng(20260)


def rodrigues(w):
    theta = np.linalg.norm(w)
    if theta < 1e-300:
        return np.eye(3)
    k = w / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * kx + (1 - math.cos(theta)) * kx @ kx


def log_rotation(r):
    cos = np.clip((np.trace(r) - 1) / 2, -1, 1)
    theta = math.acos(cos)
    v = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]]) / 2
    return v * (theta / math.sin(theta)) if theta > 1e-8 else v


def look_at(centre, target, up):
    z = target - centre
    z /= np.linalg.norm(z)
    x = np.cross(z, up)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.vstack([x, y, z])


def unit(v):
    return v / np.linalg.norm(v)


def projection(camera):
    fx, fy, w, c = camera["fx"], camera["fy"], camera["w"], camera["c"]
    k = np.array([[fx, 0, 320.0], [0, fy, 240.0], [0, 0, 1]])
    r = rodrigues(np.array(w))
    return k @ np.hstack([r, (-r @ np.array(c)).reshape(3, 1)])


def errors(ps, pixels, x):
    xh = np.append(x, 1.0)
    out = []
    for p, u in zip(ps, pixels):
        q = p @ xh
        if q[2] <= 0:
            return math.inf
        out.append(math.hypot(q[0] / q[2] - u[0], q[1] / q[2] - u[1]))
    return max(out)


def scene():
    views = int(rng.integers(2, 11))
    point = rng.uniform(-5, 5, 3)
    depth = 2 * 25 ** rng.random()
    axis = unit(rng.normal(size=3))
    spread = rng.uniform(0.1, 1.0)
    near_plane = rng.random() < 1 / 6
    cameras = []
    while len(cameras) < views:
        centre = point + unit(axis + spread * unit(rng.normal(size=3))) * depth * rng.uniform(0.7, 1.3)
        ray = unit(point - centre)
        if near_plane and not cameras:
            off = math.radians(rng.uniform(75, 88))
            side = unit(np.cross(ray, rng.normal(size=3)))
            forward = math.cos(off) * ray + math.sin(off) * side
        else:
            forward = unit(ray + 0.05 * unit(rng.normal(size=3)))
        r = look_at(centre, centre + forward, unit(rng.normal(size=3)))
        if (r @ (point - centre))[2] <= 0:
            continue
        f = rng.uniform(300, 1500)
        cameras.append({
            "fx": round(f, 2),
            "fy": round(f * rng.uniform(0.95, 1.05), 2),
            "w": [round(v, 9) for v in log_rotation(r)],
            "c": [round(v, 7) for v in centre],
        })
    sigma = 10 ** rng.uniform(-1, 1)
    ps = [projection(c) for c in cameras]
    pixels = []
    for p in ps:
        q = p @ np.append(point, 1.0)
        u = q[:2] / q[2] + rng.normal(size=2) * sigma
        pixels.append([round(u[0], 5), round(u[1], 5)])
    return cameras, pixels, ps, point, sigma


def level_problem(ps, pixels, x0, radius, weights, level):
    rows, b, cones = [], [], []
    for p, u, w in zip(ps, pixels, weights):
        a = p[0] - u[0] * p[2]
        c = p[1] - u[1] * p[2]
        e = p[2]
        x0h = np.append(x0, 1.0)
        # b - A z in SOC(3) with z = (dx / radius, s): (e.x~ + s w, (a.x~, c.x~) / g) / w.
        rows.append(np.append(-e[:3] * radius / w, -1.0))
        b.append(e @ x0h / w)
        for n in (a, c):
            rows.append(np.append(-n[:3] * radius / (w * level), 0.0))
            b.append(n @ x0h / (w * level))
        cones.append(clarabel.SecondOrderConeT(3))
    rows.append(np.zeros(4))
    b.append(1e3)
    for i in range(3):
        row = np.zeros(4)
        row[i] = -1.0
        rows.append(row)
        b.append(0.0)
    cones.append(clarabel.SecondOrderConeT(4))
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = 1e-11
    settings.tol_gap_rel = 1e-11
    settings.tol_feas = 1e-11
    solver = clarabel.DefaultSolver(
        sparse.csc_matrix((4, 4)), np.array([0, 0, 0, 1.0]),
        sparse.csc_matrix(np.array(rows)), np.array(b), cones, settings)
    solution = solver.solve()
    status = str(solution.status)
    z = np.array(solution.x)
    return status, x0 + radius * z[:3], solution.obj_val, solution.obj_val_dual


def reference(ps, pixels, x0):
    radius = min(np.linalg.norm(-np.linalg.inv(p[:, :3]) @ p[:, 3] - x0) for p in ps)
    best = x0
    upper, lower = errors(ps, pixels, x0), 0.0
    for _ in range(200):
        if upper - lower <= TOLERANCE * upper:
            break
        level = 0.5 * (lower + upper)
        weights = [p[2] @ np.append(best, 1.0) for p in ps]
        status, x, s, dual = level_problem(ps, pixels, best, radius, weights, level)
        value = errors(ps, pixels, x)
        if status in ("Solved", "AlmostSolved") and s < 0 and value < level:
            if value < upper:
                upper, best = value, x
        elif (status == "Solved" and dual > 0) or (status == "AlmostSolved" and dual > 1e-6):
            lower = level
        else:
            break
    return upper, lower


def main():
    scenes = []
    worst_gap = 0.0
    for _ in range(SCENES):
        cameras, pixels, ps, point, sigma = scene()
        upper, lower = reference(ps, pixels, point)
        worst_gap = max(worst_gap, (upper - lower) / upper)
        scenes.append({
            "cameras": [[c["fx"], c["fy"], *c["w"], *c["c"], *u] for c, u in zip(cameras, pixels)],
            "sigma": round(sigma, 4),
            "value": upper,
            "lower": lower,
        })
    with open("tests/fixtures/linf/scenes.json", "w") as f:
        json.dump({"tolerance": TOLERANCE, "principal_point": [320.0, 240.0],
                   "layout": "fx fy rotation_vector(3) centre(3) pixel(2)",
                   "scenes": scenes}, f, separators=(",", ":"))
        f.write("\n")
    print(f"{len(scenes)} scenes, worst relative bracket {worst_gap:.3e}")


if __name__ == "__main__":
    main()
