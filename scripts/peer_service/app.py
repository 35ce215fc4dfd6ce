"""A Python peer of trilab's `POST /v1/triangulate`, written as a Python engineer would:
FastAPI, orjson, every point of a request triangulated at once with numpy (the mid-point
of closest approach, vectorised) or OpenCV (`cv2.triangulatePoints`, two views, DLT), and
the same per-point diagnostics as trilab's JSON result (position, status, reprojection and
angular errors, depths, parallax) with a summary per method.

It takes the subset of trilab's request that scripts/compare-peer.sh sends: pinhole cameras
(`intrinsics` fx, fy, cx, cy and optional skew; `rotation` and `translation` or `center`),
points whose observations name cameras by index, `methods` among `midpoint` and `dlt`
(`dlt` two-view only), and `min_parallax_deg` in `options`.

Run: uvicorn --app-dir scripts/peer_service app:app --port 8090
"""

import cv2
import numpy as np
import orjson
from fastapi import FastAPI, Request
from fastapi.responses import Response

app = FastAPI()

STATUSES = ["ok", "behind_camera", "low_parallax", "degenerate"]


def cameras_of(cameras):
    """K (n, 3, 3), R (n, 3, 3), t (n, 3) and centres (n, 3)."""
    k = np.zeros((len(cameras), 3, 3))
    r = np.array([c["rotation"] for c in cameras], dtype=float)
    t = np.zeros((len(cameras), 3))
    for i, c in enumerate(cameras):
        intr = c["intrinsics"]
        k[i] = [[intr["fx"], intr.get("skew", 0.0), intr["cx"]], [0, intr["fy"], intr["cy"]], [0, 0, 1]]
        if "translation" in c:
            t[i] = c["translation"]
        else:
            t[i] = -r[i] @ np.asarray(c["center"], dtype=float)
    centres = -np.einsum("nji,nj->ni", r, t)
    return k, r, t, centres


def observations_of(points):
    """Point index, camera index and pixel of every observation, and views per point."""
    views = np.fromiter((len(p["observations"]) for p in points), dtype=np.int64, count=len(points))
    total = int(views.sum())
    point = np.repeat(np.arange(len(points)), views)
    camera = np.fromiter((o["camera"] for p in points for o in p["observations"]), dtype=np.int64, count=total)
    pixel = np.fromiter(
        (x for p in points for o in p["observations"] for x in o["pixel"]), dtype=float, count=2 * total
    ).reshape(total, 2)
    return point, camera, pixel, views


def rays(k, r, camera, pixel):
    """Unit world directions of the observations' rays."""
    homogeneous = np.column_stack([pixel, np.ones(len(pixel))])
    local = np.linalg.solve(k[camera], homogeneous[:, :, None])[:, :, 0]
    world = np.einsum("nji,nj->ni", r[camera], local)
    return world / np.linalg.norm(world, axis=1, keepdims=True)


def midpoint(point, camera, directions, centres, n):
    """Least-squares point closest to every ray of each point: sum (I - d d^T) X = sum (I - d d^T) c."""
    projector = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]
    a = np.zeros((n, 3, 3))
    b = np.zeros((n, 3))
    np.add.at(a, point, projector)
    np.add.at(b, point, np.einsum("nij,nj->ni", projector, centres[camera]))
    ok = np.abs(np.linalg.det(a)) > 1e-12
    x = np.full((n, 3), np.nan)
    x[ok] = np.linalg.solve(a[ok], b[ok][:, :, None])[:, :, 0]
    return x


def dlt(k, r, t, camera, pixel, views):
    """cv2.triangulatePoints for two-view points whose cameras are the same pair."""
    if not np.all(views == 2):
        raise ValueError("dlt takes exactly two views")
    first, second = camera[0::2], camera[1::2]
    x = np.full((len(views), 3), np.nan)
    pairs = np.unique(np.column_stack([first, second]), axis=0)
    projections = k @ np.concatenate([r, t[:, :, None]], axis=2)
    for i, j in pairs:
        rows = np.flatnonzero((first == i) & (second == j))
        homogeneous = cv2.triangulatePoints(
            projections[i], projections[j], pixel[2 * rows].T, pixel[2 * rows + 1].T
        )
        x[rows] = (homogeneous[:3] / homogeneous[3]).T
    return x


def angle_deg(a, b):
    """Angle between rows of `a` and `b`, accurate near 0 and 180 degrees."""
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=1), np.einsum("ni,ni->n", a, b)))


def diagnostics(x, k, r, t, point, camera, pixel, directions, views, min_parallax_deg):
    """Per observation: reprojection error, angular error, depth; per point: parallax, status."""
    cam = np.einsum("nij,nj->ni", r[camera], x[point]) + t[camera]
    depth = cam[:, 2]
    projected = np.einsum("nij,nj->ni", k[camera], cam)
    with np.errstate(divide="ignore", invalid="ignore"):
        reprojection = np.linalg.norm(projected[:, :2] / projected[:, 2:3] - pixel, axis=1)
        to_point = x[point] - (-np.einsum("nji,nj->ni", r[camera], t[camera]))
        to_point /= np.linalg.norm(to_point, axis=1, keepdims=True)
        angular = angle_deg(to_point, directions)
    reprojection[np.abs(projected[:, 2]) < 1e-12] = np.nan
    # Two-view parallax (the request's views are pairs): the angle between the two rays.
    first = np.concatenate([[0], np.cumsum(views)[:-1]])
    rays_a, rays_b = to_point[first], to_point[first + 1]
    parallax = angle_deg(rays_a, rays_b)
    positioned = np.all(np.isfinite(x), axis=1)
    behind = np.zeros(len(x), dtype=bool)
    np.logical_or.at(behind, point, depth <= 0)
    status = np.where(
        ~positioned, 3, np.where(behind, 1, np.where(parallax < min_parallax_deg, 2, 0))
    )
    return reprojection, angular, depth, parallax, status, positioned


def none_if_nan(values):
    return [None if v != v else v for v in values]


def method_result(name, x, diag, point, views, ids):
    reprojection, angular, depth, parallax, status, positioned = diag
    bounds = np.concatenate([[0], np.cumsum(views)]).tolist()
    reprojection_l, angular_l, depth_l = reprojection.tolist(), angular.tolist(), depth.tolist()
    x_l, parallax_l, status_l, positioned_l = x.tolist(), parallax.tolist(), status.tolist(), positioned.tolist()
    points = []
    for i in range(len(x_l)):
        a, b = bounds[i], bounds[i + 1]
        points.append(
            {
                "id": ids[i],
                "position": x_l[i] if positioned_l[i] else None,
                "status": STATUSES[status_l[i]],
                "reprojection_errors_px": none_if_nan(reprojection_l[a:b]),
                "angular_errors_deg": angular_l[a:b],
                "depths": depth_l[a:b],
                "parallax_deg": parallax_l[i] if positioned_l[i] else None,
            }
        )
    errors = reprojection[positioned[point] & np.isfinite(reprojection)]
    counts = np.bincount(status, minlength=len(STATUSES)).tolist()
    summary = {
        "points": len(points),
        "ok": counts[0],
        "behind_camera": counts[1],
        "low_parallax": counts[2],
        "degenerate": counts[3],
        "not_converged": 0,
        "undistortion_failed": 0,
        "mean_reprojection_error_px": float(errors.mean()) if errors.size else None,
        "max_reprojection_error_px": float(errors.max()) if errors.size else None,
    }
    return {"method": name, "points": points, "summary": summary}


@app.post("/v1/triangulate")
async def triangulate(request: Request):
    body = orjson.loads(await request.body())
    k, r, t, centres = cameras_of(body["cameras"])
    points = body["points"]
    point, camera, pixel, views = observations_of(points)
    ids = [p.get("id") for p in points]
    directions = rays(k, r, camera, pixel)
    min_parallax = body.get("options", {}).get("min_parallax_deg", 0.01)
    results = []
    for name in body.get("methods", ["midpoint"]):
        if name == "midpoint":
            x = midpoint(point, camera, directions, centres, len(points))
        elif name == "dlt":
            x = dlt(k, r, t, camera, pixel, views)
        else:
            return Response(
                orjson.dumps({"status": 422, "detail": f"unknown method '{name}'"}),
                status_code=422,
                media_type="application/problem+json",
            )
        diag = diagnostics(x, k, r, t, point, camera, pixel, directions, views, min_parallax)
        results.append(method_result(name, x, diag, point, views, ids))
    return Response(orjson.dumps({"results": results}), media_type="application/json")
