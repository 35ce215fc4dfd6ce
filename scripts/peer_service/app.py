"""A Python peer of trilab's `POST /v1/triangulate`, written as a Python engineer would:
FastAPI, orjson, every point of a request triangulated at once with numpy (the mid-point
of closest approach, vectorised) or OpenCV (`cv2.triangulatePoints`, two views, DLT), and
the same per-point diagnostics as trilab's JSON result (position, status, reprojection and
angular errors, depths, parallax) with a summary per method.

It takes the subset of trilab's request that scripts/compare-peer.sh sends: pinhole cameras
(`intrinsics` fx, fy, cx, cy and optional skew; `rotation` and `translation` or `center`),
points whose observations name cameras by index, `methods` among `midpoint` and `dlt`
(`dlt` two-view only), and `min_parallax_deg` and `fields` in `options`. Like trilab it
reads and writes Arrow IPC streams (pyarrow, no copy of the columns): the observations
table `point`, `camera`, `u`, `v` with the rest of the request as JSON in the schema
metadata under `trilab.request`, and one record batch per method back (`method`, `status`,
`point`, `x`, `y`, `z`) when the client accepts `application/vnd.apache.arrow.stream`.

Run: uvicorn --app-dir scripts/peer_service app:app --port 8090
"""

import gc

import cv2
import numpy as np
import orjson
import pyarrow as pa
from fastapi import FastAPI, Request
from fastapi.responses import Response

app = FastAPI()

STATUSES = ["ok", "behind_camera", "low_parallax", "degenerate"]
ARROW = "application/vnd.apache.arrow.stream"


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
    # World from pixel per camera, R^T K^-1, applied to every observation at once.
    world_from_pixel = np.einsum("nji,njk->nik", r, np.linalg.inv(k))
    world = np.einsum("nij,nj->ni", world_from_pixel[camera], homogeneous)
    return world / np.linalg.norm(world, axis=1, keepdims=True)


def first_of_each_point(views):
    """Index of each point's first observation (observations are grouped by point)."""
    return np.concatenate([[0], np.cumsum(views)[:-1]])


def midpoint(point, camera, directions, centres, views):
    """Least-squares point closest to every ray of each point: sum (I - d d^T) X = sum (I - d d^T) c."""
    n = len(views)
    projector = np.eye(3)[None] - directions[:, :, None] * directions[:, None, :]
    first = first_of_each_point(views)
    a = np.add.reduceat(projector, first, axis=0)
    b = np.add.reduceat(np.einsum("nij,nj->ni", projector, centres[camera]), first, axis=0)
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
    first = first_of_each_point(views)
    rays_a, rays_b = to_point[first], to_point[first + 1]
    parallax = angle_deg(rays_a, rays_b)
    positioned = np.all(np.isfinite(x), axis=1)
    behind = np.logical_or.reduceat(depth <= 0, first)
    status = np.where(
        ~positioned, 3, np.where(behind, 1, np.where(parallax < min_parallax_deg, 2, 0))
    )
    return reprojection, angular, depth, parallax, status, positioned


def none_if_nan(values):
    return [None if v != v else v for v in values]


def method_points(x, diag, views, ids, fields):
    """The JSON points: every field, or those of `fields`."""
    reprojection, angular, depth, parallax, status, positioned = diag
    x_l, status_l, positioned_l = x.tolist(), status.tolist(), positioned.tolist()
    if fields is not None and set(fields) <= {"position", "status"}:
        keep_position, keep_status = "position" in fields, "status" in fields
        points = []
        for i in range(len(x_l)):
            point = {"id": ids[i]}
            if keep_position:
                point["position"] = x_l[i] if positioned_l[i] else None
            if keep_status:
                point["status"] = STATUSES[status_l[i]]
            points.append(point)
        return points
    bounds = np.concatenate([[0], np.cumsum(views)]).tolist()
    reprojection_l, angular_l, depth_l = reprojection.tolist(), angular.tolist(), depth.tolist()
    parallax_l = parallax.tolist()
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
    return points


def summary_of(diag, point):
    """The method's summary, as trilab's."""
    reprojection, angular, depth, parallax, status, positioned = diag
    errors = reprojection[positioned[point] & np.isfinite(reprojection)]
    counts = np.bincount(status, minlength=len(STATUSES)).tolist()
    summary = {
        "points": len(status),
        "ok": counts[0],
        "behind_camera": counts[1],
        "low_parallax": counts[2],
        "degenerate": counts[3],
        "not_converged": 0,
        "undistortion_failed": 0,
        "mean_reprojection_error_px": float(errors.mean()) if errors.size else None,
        "max_reprojection_error_px": float(errors.max()) if errors.size else None,
    }
    return summary


def arrow_request(data):
    """The request's JSON and the observation columns of an Arrow IPC stream."""
    table = pa.ipc.open_stream(data).read_all()
    body = orjson.loads(table.schema.metadata[b"trilab.request"])
    point = table.column("point").to_numpy().astype(np.int64)
    camera = table.column("camera").to_numpy().astype(np.int64)
    pixel = np.column_stack([table.column("u").to_numpy(), table.column("v").to_numpy()])
    n = int(point[-1]) + 1 if len(point) else 0
    views = np.bincount(point, minlength=n)
    return body, point, camera, pixel, views


def arrow_response(names, positions, statuses, summaries):
    """One record batch per method: method, status, point, x, y, z."""
    methods = pa.array(names, pa.string())
    schema = pa.schema(
        [
            ("method", pa.dictionary(pa.int32(), pa.string())),
            ("status", pa.dictionary(pa.int8(), pa.string())),
            ("point", pa.uint32()),
            ("x", pa.float64()),
            ("y", pa.float64()),
            ("z", pa.float64()),
        ],
        metadata={"trilab.results": orjson.dumps([{"method": m, "summary": s} for m, s in zip(names, summaries)])},
    )
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, schema) as writer:
        for k, (x, status) in enumerate(zip(positions, statuses)):
            n = len(x)
            missing = ~np.all(np.isfinite(x), axis=1)
            columns = [
                pa.DictionaryArray.from_arrays(pa.array(np.full(n, k, dtype=np.int32)), methods),
                pa.DictionaryArray.from_arrays(pa.array(status.astype(np.int8)), pa.array(STATUSES)),
                pa.array(np.arange(n, dtype=np.uint32)),
            ] + [pa.array(x[:, axis], mask=missing) for axis in range(3)]
            writer.write_batch(pa.RecordBatch.from_arrays(columns, schema=schema))
    return sink.getvalue().to_pybytes()


@app.post("/v1/triangulate")
async def triangulate(request: Request):
    # A large request builds millions of short-lived acyclic objects (the parsed body, the
    # result's points): the cyclic collector would rescan them again and again for nothing,
    # so it is paused while a request is answered (reference counting still frees them).
    gc.disable()
    try:
        return await answer(request)
    finally:
        gc.enable()


async def answer(request):
    data = await request.body()
    if request.headers.get("content-type", "").startswith(ARROW):
        body, point, camera, pixel, views = arrow_request(data)
        ids = [None] * len(views)
    else:
        body = orjson.loads(data)
        points = body["points"]
        point, camera, pixel, views = observations_of(points)
        ids = [p.get("id") for p in points]
    k, r, t, centres = cameras_of(body["cameras"])
    directions = rays(k, r, camera, pixel)
    options = body.get("options", {})
    min_parallax = options.get("min_parallax_deg", 0.01)
    arrow_out = ARROW in request.headers.get("accept", "")
    results, names, positions, statuses, summaries = [], [], [], [], []
    for name in body.get("methods", ["midpoint"]):
        if name == "midpoint":
            x = midpoint(point, camera, directions, centres, views)
        elif name == "dlt":
            x = dlt(k, r, t, camera, pixel, views)
        else:
            return Response(
                orjson.dumps({"status": 422, "detail": f"unknown method '{name}'"}),
                status_code=422,
                media_type="application/problem+json",
            )
        diag = diagnostics(x, k, r, t, point, camera, pixel, directions, views, min_parallax)
        summary = summary_of(diag, point)
        if arrow_out:
            names.append(name)
            positions.append(x)
            statuses.append(diag[4])
            summaries.append(summary)
        else:
            points = method_points(x, diag, views, ids, options.get("fields"))
            results.append({"method": name, "points": points, "summary": summary})
    if arrow_out:
        return Response(arrow_response(names, positions, statuses, summaries), media_type=ARROW)
    return Response(orjson.dumps({"results": results}), media_type="application/json")
