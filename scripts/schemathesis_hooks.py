"""Schemathesis hooks: the rules of trilab's request bodies that JSON Schema cannot state,
applied to the generated bodies so that most of them reach the work instead of a 422.

The OpenAPI document states what it can (array shapes, enums, ranges, the "exactly one of"
choices of a camera); what is left is relational: an orthonormal rotation or a unit
quaternion, camera references below the number of cameras and distinct within a point, as
many observations per point as the methods take, ground truth of the request's own sizes,
unique ids, and a model's parameter count. `before_call` repairs only those, keeping every
other generated value, and only in the cases generated to fit the schema (the negative
cases go out as generated). Jobs are kept small (a few trials, levels and points) so that a
worker can run them during the run. `after_call` counts the answers per operation and
generation mode, and the reasons schema-valid requests were refused (pointer and detail,
indices and numbers blanked), into the JSON file SCHEMATHESIS_ANSWERS names (written at
exit), which scripts/schemathesis_acceptance.py checks. Loaded by scripts/schemathesis.sh through
SCHEMATHESIS_HOOKS.
"""

import atexit
import collections
import hashlib
import json
import math
import os
import re
import threading
import urllib.request

import pyarrow as pa
import schemathesis

# Parameters per COLMAP model, in COLMAP's order (`src/colmap/sensor/models.h`).
MODEL_PARAMS = {
    "SIMPLE_PINHOLE": 3, "PINHOLE": 4, "SIMPLE_RADIAL": 4, "RADIAL": 5, "OPENCV": 8,
    "OPENCV_FISHEYE": 8, "FULL_OPENCV": 12, "SIMPLE_RADIAL_FISHEYE": 4, "RADIAL_FISHEYE": 5,
    "THIN_PRISM_FISHEYE": 12,
}
# How many focal lengths lead each model's parameters.
MODEL_FOCALS = {"SIMPLE_PINHOLE": 1, "SIMPLE_RADIAL": 1, "RADIAL": 1,
                "SIMPLE_RADIAL_FISHEYE": 1, "RADIAL_FISHEYE": 1}
DISTORTION_LENGTHS = (4, 5, 8, 12)
ROTATION_FIELDS = ("rotation", "quaternion", "rotation_vector")
MAX_TRIALS = 3
MAX_LEVELS = 3
MAX_JOB_POINTS = 20
MAX_RECONSTRUCTION_CAMERAS = 4
# Tracks each pair of cameras shares: the eight-point solver's minimum, which the
# five-point one's is below.
TRACKS_PER_PAIR = 8


def _two_view_methods():
    """The methods that take exactly two views, from the server under test."""
    base = os.environ.get("BASE_URL")
    if not base:
        return set()
    with urllib.request.urlopen(f"{base}/v1/methods", timeout=30) as response:
        methods = json.load(response)
    return {m["id"] for m in methods if m.get("views") == {"exactly": 2}}


TWO_VIEW = _two_view_methods()


def _number(value, default, low=-1e4, high=1e4):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return default
    return min(max(float(value), low), high)


def _positive(value, default=500.0):
    return max(abs(_number(value, default)), 1.0)


def _vector(values, length, default=0.0):
    values = values if isinstance(values, list) else []
    return [_number(v, default) for v in values[:length]] + [default] * (length - len(values))


def _orthonormal(rows):
    """Gram-Schmidt on the rows of a 3x3 matrix; the identity when they are dependent."""
    if not isinstance(rows, list) or len(rows) != 3:
        return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    basis = []
    for row in (_vector(r, 3) for r in rows[:2]):
        for b in basis:
            dot = sum(x * y for x, y in zip(row, b))
            row = [x - dot * y for x, y in zip(row, b)]
        norm = math.sqrt(sum(x * x for x in row))
        if norm < 1e-6:
            return [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
        basis.append([x / norm for x in row])
    a, b = basis
    basis.append([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
    return basis


def _lens(camera):
    model = camera.get("model")
    if model in MODEL_PARAMS:
        count = MODEL_PARAMS[model]
        params = _vector(camera.get("params"), count)
        focals = MODEL_FOCALS.get(model, 2)
        for i in range(focals):
            params[i] = _positive(params[i])
        # Small distortion so that every observation can be undistorted.
        for i in range(focals + 2, count):
            params[i] = max(min(params[i], 1e-3), -1e-3)
        camera["params"] = params
        camera["width"] = int(min(max(_number(camera.get("width"), 640), 1), 1e4))
        camera["height"] = int(min(max(_number(camera.get("height"), 480), 1), 1e4))
        for field in ("intrinsics", "distortion"):
            camera.pop(field, None)
        return
    for field in ("model", "params", "width", "height"):
        camera.pop(field, None)
    k = camera.get("intrinsics") if isinstance(camera.get("intrinsics"), dict) else {}
    camera["intrinsics"] = {
        "fx": _positive(k.get("fx")), "fy": _positive(k.get("fy")),
        "cx": _number(k.get("cx"), 320.0), "cy": _number(k.get("cy"), 240.0),
        "skew": max(min(_number(k.get("skew"), 0.0), 10.0), -10.0),
    }
    distortion = camera.get("distortion")
    if isinstance(distortion, list):
        length = max([n for n in DISTORTION_LENGTHS if n <= len(distortion)], default=4)
        camera["distortion"] = [max(min(d, 1e-3), -1e-3) for d in _vector(distortion, length)]
    else:
        camera.pop("distortion", None)


def _usable_projection(camera):
    """A finite 3x4 projection whose left 3x3 is well away from singular."""
    p = camera.get("projection")
    if not isinstance(p, list) or len(p) != 3:
        return False
    rows = [_vector(r, 4, default=math.nan) for r in p]
    if any(not math.isfinite(x) for r in rows for x in r):
        return False
    (a, b, c), (d, e, f), (g, h, i) = (r[:3] for r in rows)
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    scale = max(abs(x) for r in rows for x in r[:3]) or 1.0
    camera["projection"] = rows
    return abs(det) > 1e-3 * scale ** 3


def _pose(camera, index):
    given = [f for f in ROTATION_FIELDS if camera.get(f) is not None]
    kept = given[0] if given else "rotation_vector"
    for field in ROTATION_FIELDS:
        if field != kept:
            camera.pop(field, None)
    if kept == "rotation":
        camera["rotation"] = _orthonormal(camera.get("rotation"))
    elif kept == "quaternion":
        q = _vector(camera.get("quaternion"), 4)
        norm = math.sqrt(sum(x * x for x in q))
        camera["quaternion"] = [x / norm for x in q] if norm > 1e-6 else [1.0, 0.0, 0.0, 0.0]
    else:
        camera["rotation_vector"] = [max(min(x, 3.0), -3.0)
                                     for x in _vector(camera.get("rotation_vector"), 3)]
    position = "translation" if camera.get("translation") is not None else "center"
    other = "center" if position == "translation" else "translation"
    camera.pop(other, None)
    camera[position] = _vector(camera.get(position), 3, default=float(index))


def _pose_uncertainty(camera):
    """A diagonal covariance from the generated one's diagonal, or non-negative sigmas."""
    covariance = camera.get("pose_covariance")
    if isinstance(covariance, list):
        rows = (covariance + [[]] * 6)[:6]
        diagonal = [abs(_number(row[i], 0.0)) if isinstance(row, list) and len(row) > i else 0.0
                    for i, row in enumerate(rows)]
        camera["pose_covariance"] = [[diagonal[i] if i == j else 0.0 for j in range(6)]
                                     for i in range(6)]
        camera.pop("position_sigma", None)
        camera.pop("rotation_sigma_deg", None)
    else:
        camera.pop("pose_covariance", None)
    for sigma in ("position_sigma", "rotation_sigma_deg"):
        if camera.get(sigma) is not None:
            camera[sigma] = abs(_number(camera[sigma], 0.0, high=10.0))


def _cameras(body, with_pose, limit=None):
    cameras = [c for c in body.get("cameras", []) if isinstance(c, dict)][:limit]
    while len(cameras) < 2:
        cameras.append({})
    seen = set()
    for index, camera in enumerate(cameras):
        if with_pose and _usable_projection(camera):
            # A projection replaces the lens and the pose.
            for field in ("intrinsics", "distortion", "model", "params", "width", "height",
                          "translation", "center") + ROTATION_FIELDS:
                camera.pop(field, None)
        else:
            camera.pop("projection", None)
            _lens(camera)
            if with_pose:
                _pose(camera, index)
        if with_pose:
            _pose_uncertainty(camera)
        if camera.get("id") is not None:
            if camera["id"] in seen or not isinstance(camera["id"], str):
                camera["id"] = f"camera-{index}"
            seen.add(camera["id"])
    body["cameras"] = cameras
    return len(cameras)


def _views(body, cameras):
    methods = body.get("methods")
    two_view = isinstance(methods, list) and any(m in TWO_VIEW for m in methods)
    return 2 if two_view else cameras


def _points(body, field, cameras, views, limit=None, least=1):
    points = [p for p in body.get(field, []) if isinstance(p, dict)]
    if limit is not None:
        points = points[:limit]
    points += [{} for _ in range(least - len(points))]
    ids = set()
    for i, point in enumerate(points):
        observations = [o for o in point.get("observations", []) if isinstance(o, dict)]
        count = min(max(len(observations), 2), views)
        observations = (observations + [{} for _ in range(count)])[:count]
        for j, observation in enumerate(observations):
            observation["camera"] = (i + j) % cameras
            pixel = _vector(observation.get("pixel"), 2, default=math.nan)
            # Missing coordinates spread over the image, so that tracks differ.
            observation["pixel"] = [
                pixel[0] if math.isfinite(pixel[0]) else 40.0 + 37.0 * i + 11.0 * j,
                pixel[1] if math.isfinite(pixel[1]) else 30.0 + 23.0 * i + 17.0 * j,
            ]
            if observation.get("pixel_sigma") is not None:
                observation["pixel_sigma"] = _positive(observation["pixel_sigma"], 1.0)
            if observation.get("pixel_covariance") is not None:
                c = observation["pixel_covariance"]
                a = _positive(c[0][0] if c and c[0] else 1.0, 1.0)
                b = _positive(c[1][1] if len(c) > 1 and len(c[1]) > 1 else 1.0, 1.0)
                observation["pixel_covariance"] = [[a, 0.0], [0.0, b]]
                observation.pop("pixel_sigma", None)
        point["observations"] = observations
        if point.get("id") is not None:
            if point["id"] in ids or not isinstance(point["id"], str):
                point["id"] = f"point-{i}"
            ids.add(point["id"])
    body[field] = points
    return points


def _dedupe_methods(body):
    if isinstance(body.get("methods"), list):
        body["methods"] = list(dict.fromkeys(m for m in body["methods"] if isinstance(m, str)))


def _triangulation(body, limit=None):
    _dedupe_methods(body)
    cameras = _cameras(body, with_pose=True)
    _points(body, "points", cameras, _views(body, cameras), limit)


def _reconstruction(body):
    _dedupe_methods(body)
    # A reconstruction weighs every observation alike: it takes no pixel uncertainty.
    for track in body.get("tracks", []) if isinstance(body.get("tracks"), list) else []:
        for observation in track.get("observations", []) if isinstance(track, dict) else []:
            if isinstance(observation, dict):
                observation.pop("pixel_sigma", None)
                observation.pop("pixel_covariance", None)
    # Every camera is linked to camera 0 by pairs sharing enough tracks for the relative
    # pose solvers: tracks of two views go round the cameras.
    cameras = _cameras(body, with_pose=False, limit=MAX_RECONSTRUCTION_CAMERAS)
    tracks = _points(body, "tracks", cameras, _views(body, cameras),
                     TRACKS_PER_PAIR * MAX_RECONSTRUCTION_CAMERAS,
                     least=TRACKS_PER_PAIR * cameras)
    options = body.get("options")
    ransac = options.get("ransac") if isinstance(options, dict) else None
    if isinstance(ransac, dict) and isinstance(ransac.get("min_iterations"), (int, float)) \
            and isinstance(ransac.get("max_iterations"), (int, float)):
        ransac["min_iterations"] = min(ransac["min_iterations"], ransac["max_iterations"])
    truth = body.get("ground_truth")
    if isinstance(truth, dict):
        if isinstance(truth.get("points"), list):
            truth["points"] = [_vector(p, 3) for p in (truth["points"] + [[]] * len(tracks))[
                :len(tracks)]]
        if isinstance(truth.get("cameras"), list) and len(truth["cameras"]) != cameras:
            truth.pop("cameras")
    # Observations undistort at submission: keep them inside the lens's image.
    lenses = body["cameras"]
    for track in tracks:
        for observation in track["observations"]:
            camera = lenses[observation["camera"]]
            u, v = observation["pixel"]
            if "model" in camera:
                # Within the image and within half a focal length of the principal point.
                focals = MODEL_FOCALS.get(camera["model"], 2)
                f, c = camera["params"][0], camera["params"][focals:focals + 2]
                box = (max(0.0, c[0] - f / 2), min(camera["width"] - 1.0, c[0] + f / 2),
                       max(0.0, c[1] - f / 2), min(camera["height"] - 1.0, c[1] + f / 2))
                if box[0] > box[1] or box[2] > box[3]:
                    box = (c[0], c[0], c[1], c[1])
            elif "distortion" in camera:
                k = camera["intrinsics"]
                box = (k["cx"] - k["fx"] / 2, k["cx"] + k["fx"] / 2,
                       k["cy"] - k["fy"] / 2, k["cy"] + k["fy"] / 2)
            else:
                continue
            observation["pixel"] = [min(max(u, box[0]), box[1]), min(max(v, box[2]), box[3])]


def _experiment(body):
    if body.get("preset") is not None and body.get("spec") is not None:
        body.pop("spec")
    body["trials"] = int(min(max(_number(body.get("trials"), 2), 1), MAX_TRIALS))
    if isinstance(body.get("levels"), list):
        body["levels"] = [abs(_number(level, 1.0, high=10.0)) for level in body["levels"]][
            :MAX_LEVELS] or None
    _dedupe_methods(body)
    spec = body.get("spec")
    if isinstance(spec, dict):
        for key in ("levels", "configurations", "subsets"):
            if isinstance(spec.get(key), list):
                spec[key] = spec[key][:MAX_LEVELS]
        for key in ("trials", "runs"):
            if key in spec:
                spec[key] = int(min(max(_number(spec.get(key), 2), 1), MAX_TRIALS))


def _label_part(text, first):
    """A label key or value by the server's rule: lowercase letters, digits and `-_./`
    (a value may also hold uppercase), at most 63 bytes; a key starts alphanumeric."""
    text = text if isinstance(text, str) else ""
    allowed = re.sub(r"[^a-z0-9\-_./]" if first else r"[^A-Za-z0-9\-_.]", "", text)[:63]
    if first and not re.match(r"[a-z0-9]", allowed):
        allowed = ("k" + allowed)[:63]
    return allowed


def _job_fields(body):
    """A job's name without control characters, labels by their rules, and a webhook to the
    loopback address the server under test allows (nothing listens there: each delivery
    fails and is retried, in the background)."""
    if isinstance(body.get("name"), str):
        name = "".join(c for c in body["name"] if c.isprintable())[:200]
        if name:
            body["name"] = name
        else:
            body.pop("name")
    if isinstance(body.get("labels"), dict):
        labels = {}
        for key, value in list(body["labels"].items())[:32]:
            labels[_label_part(key, True)] = _label_part(value, False)
        body["labels"] = labels
    if isinstance(body.get("notify"), dict):
        body["notify"]["url"] = "http://127.0.0.1:9/trilab-hook"


def _job(repair):
    def both(body):
        repair(body)
        _job_fields(body)
    return both


def _synchronous(body):
    """The synchronous triangulation shares the job's body schema, but it is no job: its
    name, labels and notification are a 422 by rule."""
    _triangulation(body)
    for field in ("name", "labels", "notify"):
        body.pop(field, None)


REPAIRS = {
    ("POST", "/v1/triangulate"): _synchronous,
    ("POST", "/v1/triangulations"): _job(lambda body: _triangulation(body, MAX_JOB_POINTS)),
    ("POST", "/v1/reconstructions"): _job(_reconstruction),
    ("POST", "/v1/experiments"): _job(_experiment),
}


def _integral(value):
    """Integral floats as integers: JSON Schema's `integer` admits 1.0, Rust's integer
    fields do not, and a float field reads 1 as 1.0."""
    if isinstance(value, dict):
        return {k: _integral(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_integral(v) for v in value]
    if isinstance(value, float) and value.is_integer() and abs(value) < 2 ** 53:
        return int(value)
    return value


_lock = threading.Lock()
_answers = collections.defaultdict(collections.Counter)
_rejections = collections.defaultdict(collections.Counter)


def _mode(case):
    meta = getattr(case, "meta", None)
    return str(meta.generation.mode) if meta is not None else "positive"


ARROW = "application/vnd.apache.arrow.stream"


def _arrow_triangulation():
    """A valid Arrow IPC triangulation body: one point seen by two cameras one unit apart,
    the cameras and methods as JSON in the schema metadata (docs/api.md)."""
    camera = lambda x: {  # noqa: E731
        "intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
        "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "center": [x, 0.0, -5.0],
    }
    request = {"cameras": [camera(0.0), camera(1.0)], "methods": ["midpoint"]}
    table = pa.table(
        {
            "point": pa.array([0, 0], pa.uint32()),
            "camera": pa.array([0, 1], pa.uint32()),
            "u": pa.array([320.0, 260.0], pa.float64()),
            "v": pa.array([240.0, 240.0], pa.float64()),
        }
    ).replace_schema_metadata({"trilab.request": json.dumps(request)})
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    return sink.getvalue().to_pybytes()


ARROW_TRIANGULATION = _arrow_triangulation()


@schemathesis.serializer(ARROW)
def arrow_serializer(ctx, value):
    """The spec gives an Arrow body as a string (its example describes the layout), which
    no generator can turn into a stream: a string becomes a valid stream, anything else
    its JSON text, which the server refuses as a malformed stream."""
    if isinstance(value, str):
        return ARROW_TRIANGULATION
    return json.dumps(value).encode()


@schemathesis.hook
def before_call(ctx, case, **kwargs):
    """Repairs the bodies of schema-valid cases; negative cases go out as generated."""
    operation = ctx.operation
    repair = REPAIRS.get((operation.method.upper(), operation.path))
    if _mode(case) == "positive" and isinstance(case.body, dict):
        if repair is not None:
            repair(case.body)
        case.body = _integral(case.body)
    if _mode(case) == "positive":
        _key_per_body(case)


def _key_per_body(case):
    """An Idempotency-Key names one submission: the generator repeats a few keys over
    different bodies (each a 422 by the key's rule), so a positive case's key is made from
    the generated key and its body. The same key with the same body still replays the job."""
    headers = case.headers or {}
    name = next((h for h in headers if h.lower() == "idempotency-key"), None)
    if name is None:
        return
    body = json.dumps(case.body, sort_keys=True, default=str)
    digest = hashlib.sha256(f"{headers[name]}\n{body}".encode()).hexdigest()
    headers[name] = f"st-{digest[:40]}"
    case.headers = headers


@schemathesis.hook
def after_call(ctx, case, response):
    """Counts the answers per operation and generation mode, for the acceptance summary.
    Arrow bodies (see `arrow_serializer`) are counted apart."""
    arrow = str(getattr(case, "media_type", None) or "").startswith("application/vnd.apache.arrow")
    mode = f"{_mode(case)}-arrow" if arrow else _mode(case)
    key = f"{ctx.operation.method.upper()} {ctx.operation.path} {mode}"
    reason = None
    if mode == "positive" and response.status_code in (400, 422):
        try:
            problem = response.json()
            pointer = re.sub(r"/\d+", "/*", str(problem.get("pointer", "")))
            detail = re.sub(r"-?\d[\d.]*(e[+-]?\d+)?", "N", str(problem.get("detail")))
            reason = f"{response.status_code} {pointer}: {detail}"
        except ValueError:
            reason = f"{response.status_code} (no problem document)"
    with _lock:
        _answers[key][str(response.status_code)] += 1
        if reason is not None:
            _rejections[key][reason] += 1


@atexit.register
def _write_answers():
    path = os.environ.get("SCHEMATHESIS_ANSWERS")
    if path:
        with _lock, open(path, "w") as out:
            json.dump({"answers": _answers, "rejections": _rejections}, out, indent=1,
                      sort_keys=True)
