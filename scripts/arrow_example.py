#!/usr/bin/env python3
"""Triangulates one generated request through a running trilab as JSON and as Apache Arrow
IPC streams (pyarrow), and fails unless the Arrow results hold the JSON result's numbers.

Usage: TRILAB_URL=http://127.0.0.1:8080 scripts/arrow_example.py
(scripts/arrow-example.sh starts a server and runs it; scripts/test.sh runs that.)

The request: two cameras one unit apart, N points in front of them seen in both with a
little pixel noise, methods mid-point and L2, covariances asked for. It is sent three ways:
JSON in and out (the reference), JSON in and Arrow out, Arrow in and Arrow out; and once as
a job whose result is read back as Arrow. The layout is docs/api.md, "Arrow IPC streams".
"""

import json
import os
import sys
import time
import urllib.request

import numpy as np
import pyarrow as pa

ARROW = "application/vnd.apache.arrow.stream"
N = 2000


def camera(x):
    return {
        "intrinsics": {"fx": 800.0, "fy": 800.0, "cx": 640.0, "cy": 480.0},
        "rotation": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        "center": [x, 0.0, 0.0],
    }


def scene(rng):
    """Cameras, and per observation its point index, camera index and pixel."""
    cameras = [camera(0.0), camera(1.0)]
    world = np.column_stack(
        [rng.uniform(-2, 2, N), rng.uniform(-1.5, 1.5, N), rng.uniform(4, 12, N)]
    )
    point = np.repeat(np.arange(N, dtype=np.uint32), 2)
    cam = np.tile(np.array([0, 1], dtype=np.uint32), N)
    centre_x = np.array([0.0, 1.0])[cam]
    xyz = world[point]
    u = 800.0 * (xyz[:, 0] - centre_x) / xyz[:, 2] + 640.0 + rng.normal(0, 0.5, 2 * N)
    v = 800.0 * xyz[:, 1] / xyz[:, 2] + 480.0 + rng.normal(0, 0.5, 2 * N)
    return cameras, point, cam, u, v


def post(url, body, content_type, accept):
    request = urllib.request.Request(
        url, data=body, headers={"content-type": content_type, "accept": accept}
    )
    with urllib.request.urlopen(request) as response:
        assert response.headers["content-type"] == accept, response.headers["content-type"]
        return response.read()


def get(url, accept):
    request = urllib.request.Request(url, headers={"accept": accept})
    with urllib.request.urlopen(request) as response:
        return response.read()


def arrow_request(meta, point, cam, u, v):
    """The Arrow body: the observations table, the rest of the request in its metadata."""
    table = pa.table(
        {
            "point": pa.array(point, pa.uint32()),
            "camera": pa.array(cam, pa.uint32()),
            "u": pa.array(u, pa.float64()),
            "v": pa.array(v, pa.float64()),
        }
    ).replace_schema_metadata({"trilab.request": json.dumps(meta)})
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    return sink.getvalue().to_pybytes()


def column(batch, name):
    return batch.column(batch.schema.get_field_index(name))


def check(arrow_bytes, expected, what):
    """Fails unless the stream holds exactly the JSON result's numbers."""
    reader = pa.ipc.open_stream(arrow_bytes)
    entries = json.loads(reader.schema.metadata[b"trilab.results"])
    batches = list(reader)
    results = expected["results"]
    assert len(batches) == len(results) == len(entries), what
    for entry, batch, result in zip(entries, batches, results):
        method = result["method"]
        assert entry["method"] == method and entry["summary"] == result["summary"], what
        assert set(column(batch, "method").to_pylist()) == {method}, what
        points = result["points"]
        assert batch.num_rows == len(points), what
        assert column(batch, "point").to_pylist() == list(range(len(points))), what
        assert column(batch, "status").to_pylist() == [p["status"] for p in points], what
        for axis, name in enumerate("xyz"):
            got = column(batch, name).to_pylist()
            want = [None if p["position"] is None else p["position"][axis] for p in points]
            assert got == want, f"{what}: {method} {name}"
        for name in ["reprojection_errors_px", "angular_errors_deg", "depths", "parallax_deg"]:
            assert column(batch, name).to_pylist() == [p[name] for p in points], (what, name)
        covariance = column(batch, "covariance").to_pylist()
        want = [None if p["covariance"] is None else sum(p["covariance"], []) for p in points]
        assert covariance == want, f"{what}: {method} covariance"
        xyz = np.column_stack(
            [column(batch, c).to_numpy(zero_copy_only=False) for c in "xyz"]
        )
        print(f"{what}: {method}: {batch.num_rows} points, mean depth {np.nanmean(xyz[:, 2]):.3f}")


def main():
    url = os.environ.get("TRILAB_URL", "http://127.0.0.1:8080").rstrip("/")
    cameras, point, cam, u, v = scene(np.random.default_rng(7))
    meta = {"cameras": cameras, "methods": ["midpoint", "l2"], "options": {"covariance": True}}
    points = [
        {
            "observations": [
                {"camera": int(cam[k]), "pixel": [float(u[k]), float(v[k])]}
                for k in (2 * i, 2 * i + 1)
            ]
        }
        for i in range(N)
    ]
    json_body = json.dumps({**meta, "points": points}).encode()
    expected = json.loads(
        post(f"{url}/v1/triangulate", json_body, "application/json", "application/json")
    )
    arrow_body = arrow_request(meta, point, cam, u, v)
    check(post(f"{url}/v1/triangulate", json_body, "application/json", ARROW), expected, "json in")
    check(post(f"{url}/v1/triangulate", arrow_body, ARROW, ARROW), expected, "arrow in")

    job = json.loads(post(f"{url}/v1/triangulations", arrow_body, ARROW, "application/json"))
    for _ in range(600):
        status = json.loads(get(f"{url}/v1/jobs/{job['id']}", "application/json"))["status"]
        if status in ("succeeded", "failed", "cancelled"):
            break
        time.sleep(0.1)
    assert status == "succeeded", status
    check(get(f"{url}/v1/jobs/{job['id']}/result", ARROW), expected, "job")
    print("arrow results equal the json result")
    return 0


if __name__ == "__main__":
    sys.exit(main())
