#!/usr/bin/env python3
"""Independent bundle adjustment references for trilab's `sfm::bundle_adjustment::adjust`.

Run from the repository root:
    python3 -m venv .venv
    .venv/bin/pip install -r scripts/requirements-fixtures.txt
    .venv/bin/python scripts/ba_fixtures.py
It writes tests/fixtures/bundle-adjustment/problems.json, read by tests/bundle_adjustment.rs
(no Python needed there). The output is deterministic: running it again rewrites the same file.

Each problem: 3 to 11 pinhole cameras (COLMAP's PINHOLE: fx, fy, cx, cy; 640 x 480) on a
ring about a cloud of 20 to 500 points, every point seen by every camera that has it in its
image, Gaussian pixel noise (0.3 to 1 px), in some problems gross outliers (30 to 80 px),
a loss (squared, Huber or Cauchy, scale in px) and, in one, every camera's focal lengths and
principal point free. The start is the truth perturbed: rotations by about 0.01 rad,
centres and points by about 1 % of the scene, focal lengths by 1 % and principal points by
2 px where they are free. Numbers are rounded to 12 significant digits before solving, so
the reference starts from exactly the numbers in the file; a camera is written as its
cam_from_world rotation and translation t, and its centre is -R^T t on both sides (the
rounded R is orthonormal only to 1e-12, so a written centre would not round-trip).

The reference is scipy.optimize.least_squares (method 'trf', x_scale 'jac', the sparse
structure of the Jacobian given as jac_sparsity with 3-point differences, its LSMR
subproblem solved to atol = btol = 1e-14 rather than the default 1e-8, ftol = xtol =
gtol = 1e-15, at most 400 evaluations without a loss and 1500 with one) on the same
manifold as trilab:
    camera 0's pose fixed;
    R_j = exp([w_j]x) R_j0 for j >= 1 (R the cam_from_world rotation);
    c_1 = c_0 + D normalize(u + B delta / D), D = |c_1 - c_0| and u the start's direction,
        B an orthonormal basis of the plane orthogonal to u (the scale gauge);
    c_j free for j >= 2, the points free, the free intrinsics added in pixels.
The residual of an observation with error e (2 px) and s = |e|^2 is sqrt(rho(s) / s) e, so
that the sum of squared residuals is trilab's cost sum rho(s) (scipy's own `loss` acts on
each residual component, not on an observation's squared error). `final_cost` is that sum
at scipy's solution, recomputed here; `initial_cost` the same at the start.
"""

import json
import math
import pathlib

import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix

rng = np.random.default_rng(20261221)
WIDTH, HEIGHT = 640, 480
OUT = pathlib.Path("tests/fixtures/bundle-adjustment/problems.json")


def rodrigues(w):
    theta = np.linalg.norm(w)
    if theta < 1e-300:
        return np.eye(3)
    k = w / theta
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(theta) * kx + (1 - math.cos(theta)) * kx @ kx


def look_at(centre, target, up):
    z = target - centre
    z /= np.linalg.norm(z)
    down = -(up - z * (up @ z))
    y = down / np.linalg.norm(down)
    x = np.cross(y, z)
    return np.vstack([x, y, z])


def rounded(a):
    return np.array([float(f"{v:.12g}") for v in np.ravel(a)]).reshape(np.shape(a))


def loss(kind, scale, s):
    c2 = scale * scale
    if kind == "squared":
        return s
    if kind == "huber":
        return np.where(s <= c2, s, 2 * scale * np.sqrt(s) - c2)
    return c2 * np.log1p(s / c2)


def sphere_basis(u):
    axis = np.eye(3)[int(np.argmin(np.abs(u)))]
    b1 = axis - u * (u @ axis)
    b1 /= np.linalg.norm(b1)
    return np.column_stack([b1, np.cross(u, b1)])


class Problem:
    def __init__(self, k, rotations, centres, points, observations, kind, scale, refine):
        self.k0, self.r0, self.c0 = k, rotations, centres
        self.points0, self.obs = points, observations
        self.kind, self.scale, self.refine = kind, scale, refine
        self.m = len(rotations)
        self.distance = np.linalg.norm(centres[1] - centres[0])
        self.u = (centres[1] - centres[0]) / self.distance
        self.basis = sphere_basis(self.u)
        self.cam_size = 3 * (self.m - 1) + 2 + 3 * (self.m - 2) + (4 * self.m if refine else 0)

    def x0(self):
        cams = np.zeros(self.cam_size)
        at = 3 * (self.m - 1) + 2
        for j in range(2, self.m):
            cams[at : at + 3] = self.c0[j]
            at += 3
        if self.refine:
            cams[at:] = np.ravel(self.k0)
        return np.concatenate([cams, np.ravel(self.points0)])

    def unpack(self, x):
        rotations = [self.r0[0]] + [rodrigues(x[3 * (j - 1) : 3 * j]) @ self.r0[j] for j in range(1, self.m)]
        at = 3 * (self.m - 1)
        delta = x[at : at + 2]
        at += 2
        direction = self.u + self.basis @ delta / self.distance
        centres = [self.c0[0], self.c0[0] + self.distance * direction / np.linalg.norm(direction)]
        for _ in range(2, self.m):
            centres.append(x[at : at + 3])
            at += 3
        k = x[at : at + 4 * self.m].reshape(self.m, 4) if self.refine else self.k0
        points = x[self.cam_size :].reshape(-1, 3)
        return np.array(rotations), np.array(centres), k, points

    def errors(self, x):
        rotations, centres, k, points = self.unpack(x)
        cam, pt = self.obs[:, 0].astype(int), self.obs[:, 1].astype(int)
        p = np.einsum("nij,nj->ni", rotations[cam], points[pt] - centres[cam])
        kk = k[cam]
        u = kk[:, 0] * p[:, 0] / p[:, 2] + kk[:, 2]
        v = kk[:, 1] * p[:, 1] / p[:, 2] + kk[:, 3]
        return np.column_stack([u - self.obs[:, 2], v - self.obs[:, 3]])

    def residuals(self, x):
        e = self.errors(x)
        s = np.sum(e * e, axis=1)
        factor = np.ones_like(s)
        positive = s > 0
        factor[positive] = np.sqrt(loss(self.kind, self.scale, s[positive]) / s[positive])
        return (e * factor[:, None]).ravel()

    def cost(self, x):
        e = self.errors(x)
        return float(np.sum(loss(self.kind, self.scale, np.sum(e * e, axis=1))))

    def sparsity(self):
        n = len(self.obs)
        structure = lil_matrix((2 * n, self.cam_size + 3 * len(self.points0)), dtype=int)
        for i, (cam, pt, _, _) in enumerate(self.obs):
            cam, pt = int(cam), int(pt)
            columns = []
            if cam >= 1:
                columns += range(3 * (cam - 1), 3 * cam)
            if cam == 1:
                columns += [3 * (self.m - 1), 3 * (self.m - 1) + 1]
            if cam >= 2:
                start = 3 * (self.m - 1) + 2 + 3 * (cam - 2)
                columns += range(start, start + 3)
            if self.refine:
                start = 3 * (self.m - 1) + 2 + 3 * (self.m - 2) + 4 * cam
                columns += range(start, start + 4)
            columns += range(self.cam_size + 3 * pt, self.cam_size + 3 * pt + 3)
            for row in (2 * i, 2 * i + 1):
                structure[row, columns] = 1
        return structure


def build(name, cameras, points, noise, outlier_fraction, kind, scale, refine):
    angles = np.sort(rng.uniform(0, 2 * math.pi, cameras))
    spread = rng.uniform(0.6, 1.2)
    ks, rotations, centres, starts_r, starts_c, starts_k = [], [], [], [], [], []
    for a in angles:
        centre = np.array([6 * math.cos(a * spread), 6 * math.sin(a * spread), rng.uniform(-1, 1)])
        r = look_at(centre, rng.normal(0, 0.3, 3), np.array([0.0, 0.0, 1.0]))
        f = rng.uniform(600, 900)
        k = np.array([f, f * rng.uniform(0.98, 1.02), 320 + rng.uniform(-10, 10), 240 + rng.uniform(-10, 10)])
        ks.append(k)
        rotations.append(r)
        centres.append(centre)
        starts_r.append(rodrigues(rng.normal(0, 0.01, 3)) @ r)
        starts_c.append(centre + rng.normal(0, 0.06, 3))
        starts_k.append(k + (np.concatenate([k[:2] * rng.normal(0, 0.01, 2), rng.normal(0, 2, 2)]) if refine else 0))
    truth = rng.uniform(-1.5, 1.5, (points, 3))
    observations = []
    for j in range(cameras):
        for i, x in enumerate(truth):
            p = rotations[j] @ (x - centres[j])
            uv = ks[j][:2] * p[:2] / p[2] + ks[j][2:]
            if p[2] > 0 and 0 <= uv[0] < WIDTH and 0 <= uv[1] < HEIGHT:
                uv = uv + rng.normal(0, noise, 2)
                if rng.random() < outlier_fraction:
                    angle = rng.uniform(0, 2 * math.pi)
                    uv = uv + rng.uniform(30, 80) * np.array([math.cos(angle), math.sin(angle)])
                observations.append([j, i, uv[0], uv[1]])
    observations = np.array(observations)
    counts = np.bincount(observations[:, 1].astype(int), minlength=points)
    keep = np.flatnonzero(counts >= 2)
    remap = -np.ones(points, dtype=int)
    remap[keep] = np.arange(len(keep))
    observations = observations[counts[observations[:, 1].astype(int)] >= 2]
    observations[:, 1] = remap[observations[:, 1].astype(int)]
    start_points = truth[keep] + rng.normal(0, 0.03, (len(keep), 3))
    start_rotations = [rounded(r) for r in starts_r]
    start_translations = [rounded(-r @ c) for r, c in zip(starts_r, starts_c)]
    problem = Problem(
        rounded(np.array(starts_k)),
        start_rotations,
        [-r.T @ t for r, t in zip(start_rotations, start_translations)],
        rounded(start_points),
        np.column_stack([observations[:, :2], rounded(observations[:, 2:])]),
        kind,
        scale,
        refine,
    )
    x0 = problem.x0()
    result = least_squares(
        problem.residuals,
        x0,
        jac="3-point",
        jac_sparsity=problem.sparsity(),
        method="trf",
        x_scale="jac",
        tr_options={"atol": 1e-14, "btol": 1e-14},
        ftol=1e-15,
        xtol=1e-15,
        gtol=1e-15,
        max_nfev=400 if kind == "squared" else 1500,
    )
    print(f"{name}: {len(observations)} observations, cost {problem.cost(x0):.6g} -> "
          f"{problem.cost(result.x):.12g} ({result.nfev} evaluations, status {result.status})")
    return {
        "name": name,
        "width": WIDTH,
        "height": HEIGHT,
        "cameras": [
            {"params": list(problem.k0[j]), "rotation": problem.r0[j].tolist(), "translation": list(start_translations[j])}
            for j in range(cameras)
        ],
        "points": problem.points0.tolist(),
        "observations": [[int(o[0]), int(o[1]), float(o[2]), float(o[3])] for o in problem.obs],
        "loss": kind,
        "loss_scale_px": scale,
        "refine_intrinsics": refine,
        "initial_cost": problem.cost(x0),
        "final_cost": problem.cost(result.x),
        "scipy_evaluations": int(result.nfev),
        "scipy_status": int(result.status),
    }


def main():
    problems = [
        build("three-cameras", 3, 20, 0.5, 0.0, "squared", 1.0, False),
        build("five-cameras-huber", 5, 80, 0.8, 0.05, "huber", 2.0, False),
        build("six-cameras-intrinsics", 6, 120, 0.3, 0.0, "squared", 1.0, True),
        build("eight-cameras-cauchy", 8, 200, 1.0, 0.2, "cauchy", 1.5, False),
        build("eleven-cameras", 11, 500, 0.5, 0.0, "squared", 1.0, False),
    ]
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps({"problems": problems}, indent=None, separators=(",", ":")) + "\n")


if __name__ == "__main__":
    main()
