#!/usr/bin/env python3
"""Times the same `POST /v1/triangulate` requests on trilab and on the Python peer
(scripts/peer_service/app.py), prints each median and the ratio, and writes the table into
docs/benchmarks.md between its peer-comparison markers.

Usage: compare.py TRILAB_URL PEER_URL [--repeats N] [--no-write]

The requests are those of benches/api.rs: two cameras one unit apart (f = 800 px), points
4 to 8 units away with uniform pixel noise of half a pixel, seeded. Each request is sent
once to warm up, then `--repeats` times; the time is the client's wall time from sending
the body to having read the whole response, both servers on this machine's loopback.
"""

import argparse
import datetime
import json
import os
import pathlib
import platform
import statistics
import sys
import time
import urllib.request

import numpy as np

CASES = [(1_000, "midpoint"), (100_000, "midpoint"), (100_000, "dlt")]
BEGIN = "<!-- peer comparison: begin (scripts/compare-peer.sh writes this section) -->"
END = "<!-- peer comparison: end -->"


def body(points, method, seed=1):
    rng = np.random.default_rng(seed)
    f, cx, cy = 800.0, 640.0, 480.0
    centres = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    cameras = [
        {
            "intrinsics": {"fx": f, "fy": f, "cx": cx, "cy": cy},
            "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
            "center": c.tolist(),
        }
        for c in centres
    ]
    world = np.column_stack(
        [rng.uniform(-1.5, 2.5, points), rng.uniform(-1.5, 1.5, points), rng.uniform(4, 8, points)]
    )
    observations = []
    for camera, centre in enumerate(centres):
        z = world[:, 2] - centre[2]
        u = f * (world[:, 0] - centre[0]) / z + cx + rng.uniform(-0.5, 0.5, points)
        v = f * (world[:, 1] - centre[1]) / z + cy + rng.uniform(-0.5, 0.5, points)
        observations.append(np.column_stack([u, v]).tolist())
    request = {
        "cameras": cameras,
        "points": [
            {"observations": [{"camera": c, "pixel": observations[c][i]} for c in (0, 1)]}
            for i in range(points)
        ],
        "methods": [method],
    }
    return json.dumps(request).encode()


def timed(url, data):
    request = urllib.request.Request(
        f"{url}/v1/triangulate", data=data, headers={"content-type": "application/json"}
    )
    start = time.perf_counter()
    with urllib.request.urlopen(request) as response:
        payload = response.read()
    elapsed = time.perf_counter() - start
    return elapsed, payload


def median_time(url, data, repeats):
    _, payload = timed(url, data)
    times = [timed(url, data)[0] for _ in range(repeats)]
    return statistics.median(times), payload


def same_positions(a, b):
    """Largest distance between the two servers' positions (both JSON results)."""
    pa = [p["position"] for p in json.loads(a)["results"][0]["points"]]
    pb = [p["position"] for p in json.loads(b)["results"][0]["points"]]
    both = [(x, y) for x, y in zip(pa, pb) if x is not None and y is not None]
    return max(float(np.linalg.norm(np.subtract(x, y))) for x, y in both)


def fmt(seconds):
    return f"{seconds * 1e3:.1f} ms" if seconds >= 1e-3 else f"{seconds * 1e6:.0f} us"


def table(rows, repeats):
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        BEGIN,
        "## trilab and a Python peer",
        "",
        f"Measured {now} on this page's machine ({os.cpu_count()} logical cores, "
        f"{platform.python_implementation()} {platform.python_version()}) by "
        "`scripts/compare-peer.sh`: trilab's release build and scripts/peer_service (FastAPI, "
        "orjson, numpy, OpenCV's `triangulatePoints`) answering the same JSON "
        f"`POST /v1/triangulate` requests on loopback; median client wall time of {repeats} "
        "requests after one warm-up. The peer answers the fields of trilab's default "
        "document (position, status, errors, depths, parallax, summary).",
        "",
        "| points | method | request | trilab | peer | peer / trilab | largest position difference |",
        "|---|---|---|---|---|---|---|",
    ]
    for points, method, size, ours, theirs, difference in rows:
        lines.append(
            f"| {points} | `{method}` | {size / 1e6:.1f} MB | {fmt(ours)} | {fmt(theirs)} "
            f"| {theirs / ours:.1f} | {difference:.1e} |"
        )
    lines.append(END)
    return "\n".join(lines)


def write(page, section):
    text = page.read_text()
    if BEGIN in text and END in text:
        head, rest = text.split(BEGIN, 1)
        tail = rest.split(END, 1)[1]
        text = head + section + tail
    else:
        text = text.rstrip("\n") + "\n\n" + section + "\n"
    page.write_text(text)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("trilab")
    parser.add_argument("peer")
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--no-write", action="store_true")
    args = parser.parse_args()
    rows = []
    for points, method in CASES:
        data = body(points, method)
        ours, our_payload = median_time(args.trilab, data, args.repeats)
        theirs, their_payload = median_time(args.peer, data, args.repeats)
        difference = same_positions(our_payload, their_payload)
        rows.append((points, method, len(data), ours, theirs, difference))
        print(
            f"{points:>7} {method:<9} trilab {fmt(ours):>9}  peer {fmt(theirs):>9}  "
            f"peer/trilab {theirs / ours:5.1f}  largest position difference {difference:.1e}"
        )
    section = table(rows, args.repeats)
    if not args.no_write:
        page = pathlib.Path(__file__).resolve().parents[2] / "docs" / "benchmarks.md"
        write(page, section)
        print(f"written to {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
