#!/usr/bin/env python3
"""Times the same `POST /v1/triangulate` requests on trilab and on the Python peer
(scripts/peer_service/app.py), prints each median and the ratios, and writes the table into
docs/benchmarks.md between its peer-comparison markers.

Each case is sent in one of three forms, to both servers alike: JSON with the full default
document back, JSON with `options.fields = ["position", "status"]`, and Arrow IPC streams
both ways. Two ratios are printed: against the peer answering the same form, and against
the peer's full JSON answer to the same points (what a caller of the peer gets today).

Usage: compare.py TRILAB_URL PEER_URL [--trilab-pid P --peer-pid Q] [--repeats N] [--no-write]

With the servers' process ids (scripts/compare-peer.sh gives them, the servers just
started) it first measures each server's resident memory (VmRSS and the peak VmHWM of
/proc/PID/status): idle, after one 100 000-point full JSON request, and after eight such
requests sent at once.

The requests are those of benches/api.rs: two cameras one unit apart (f = 800 px), points
4 to 8 units away with uniform pixel noise of half a pixel, seeded. Each request is sent
once to warm up, then `--repeats` times; the time is the client's wall time from sending
the body to having read the whole response, both servers on this machine's loopback.
"""

import argparse
import concurrent.futures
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
import pyarrow as pa

ARROW = "application/vnd.apache.arrow.stream"
FULL, FIELDS, BINARY = "JSON, full document", "JSON, position and status", "Arrow both ways"
CASES = [
    (1_000, "midpoint", FULL),
    (100_000, "midpoint", FULL),
    (100_000, "dlt", FULL),
    (100_000, "midpoint", FIELDS),
    (100_000, "midpoint", BINARY),
]
BEGIN = "<!-- peer comparison: begin (scripts/compare-peer.sh writes this section) -->"
END = "<!-- peer comparison: end -->"


def scene(points, method, seed=1):
    """The cameras, the observations (per camera an (n, 2) array) and the methods."""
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
        observations.append(np.column_stack([u, v]))
    return cameras, observations, [method]


def body(points, method, form):
    """The request body and its content type."""
    cameras, observations, methods = scene(points, method)
    if form == BINARY:
        n = len(observations[0])
        table = pa.table(
            {
                "point": pa.array(np.repeat(np.arange(n, dtype=np.uint32), 2)),
                "camera": pa.array(np.tile(np.array([0, 1], dtype=np.uint32), n)),
                "u": pa.array(np.column_stack([o[:, 0] for o in observations]).ravel()),
                "v": pa.array(np.column_stack([o[:, 1] for o in observations]).ravel()),
            }
        ).replace_schema_metadata(
            {"trilab.request": json.dumps({"cameras": cameras, "methods": methods})}
        )
        sink = pa.BufferOutputStream()
        with pa.ipc.new_stream(sink, table.schema) as writer:
            writer.write_table(table)
        return sink.getvalue().to_pybytes(), ARROW
    pixels = [o.tolist() for o in observations]
    request = {
        "cameras": cameras,
        "points": [
            {"observations": [{"camera": c, "pixel": pixels[c][i]} for c in (0, 1)]}
            for i in range(len(pixels[0]))
        ],
        "methods": methods,
    }
    if form == FIELDS:
        request["options"] = {"fields": ["position", "status"]}
    return json.dumps(request).encode(), "application/json"


def timed(url, data, content_type):
    accept = ARROW if content_type == ARROW else "application/json"
    request = urllib.request.Request(
        f"{url}/v1/triangulate",
        data=data,
        headers={"content-type": content_type, "accept": accept},
    )
    start = time.perf_counter()
    with urllib.request.urlopen(request) as response:
        payload = response.read()
    elapsed = time.perf_counter() - start
    return elapsed, payload


def median_time(url, data, content_type, repeats):
    _, payload = timed(url, data, content_type)
    times = [timed(url, data, content_type)[0] for _ in range(repeats)]
    return statistics.median(times), payload


def positions(payload, form):
    """The first method's positions, (n, 3) with NaN where there is none."""
    if form == BINARY:
        table = pa.ipc.open_stream(payload).read_all()
        return np.column_stack(
            [table.column(axis).to_numpy(zero_copy_only=False) for axis in "xyz"]
        ).astype(float)
    points = json.loads(payload)["results"][0]["points"]
    return np.array(
        [p["position"] if p["position"] is not None else [np.nan] * 3 for p in points]
    )


def largest_difference(a, b, form):
    """Largest distance between the two servers' positions, over points both position."""
    distance = np.linalg.norm(positions(a, form) - positions(b, form), axis=1)
    return float(np.nanmax(distance))


def arrow_job(url, data):
    """Seconds from submitting an Arrow triangulation job to having read its Arrow result,
    and the result's bytes."""
    start = time.perf_counter()
    request = urllib.request.Request(
        f"{url}/v1/triangulations", data=data, headers={"content-type": ARROW}
    )
    with urllib.request.urlopen(request) as response:
        job = json.loads(response.read())
    while job["status"] in ("queued", "running"):
        time.sleep(0.005)
        with urllib.request.urlopen(f"{url}/v1/jobs/{job['id']}") as response:
            job = json.loads(response.read())
    if job["status"] != "succeeded":
        raise RuntimeError(f"the job ended {job['status']}: {job.get('error')}")
    request = urllib.request.Request(
        f"{url}/v1/jobs/{job['id']}/result", headers={"accept": ARROW}
    )
    with urllib.request.urlopen(request) as response:
        payload = response.read()
    return time.perf_counter() - start, payload


def memory_mb(pid):
    """Resident and peak resident memory of a process, MB."""
    fields = {}
    for line in pathlib.Path(f"/proc/{pid}/status").read_text().splitlines():
        key, _, value = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            fields[key] = int(value.split()[0]) / 1024
    return fields["VmRSS"], fields["VmHWM"]


def memory(url, pid, data, content_type):
    """Idle resident memory, the peak after one request and the peak after eight at once."""
    idle, _ = memory_mb(pid)
    _, response = timed(url, data, content_type)
    one = memory_mb(pid)[1]
    with concurrent.futures.ThreadPoolExecutor(8) as pool:
        list(pool.map(lambda _: timed(url, data, content_type), range(8)))
    eight = memory_mb(pid)[1]
    return idle, one, eight, len(response)


def memory_table(rows, request_bytes):
    lines = [
        "",
        "### Resident memory",
        "",
        "Each server just started, then one 100 000-point full JSON request "
        f"({request_bytes / 1e6:.1f} MB), then eight of them at once: the resident memory "
        "when idle and the peak (VmHWM of /proc/PID/status) after each.",
        "",
        "| server | idle | peak, one request | peak, eight at once | one request's body + response | peak over idle / (body + response) |",
        "|---|---|---|---|---|---|",
    ]
    for name, (idle, one, eight, response_bytes) in rows:
        io_mb = (request_bytes + response_bytes) / 1e6
        lines.append(
            f"| {name} | {idle:.0f} MB | {one:.0f} MB | {eight:.0f} MB | {io_mb:.1f} MB "
            f"| {(one - idle) / io_mb:.1f} |"
        )
    return lines


def fmt(seconds):
    return f"{seconds * 1e3:.1f} ms" if seconds >= 1e-3 else f"{seconds * 1e6:.0f} us"


def table(rows, repeats, memory_rows, request_bytes, job):
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    lines = [
        BEGIN,
        "## trilab and a Python peer",
        "",
        f"Measured {now} on this page's machine ({os.cpu_count()} logical cores, "
        f"{platform.python_implementation()} {platform.python_version()}) by "
        "`scripts/compare-peer.sh`: trilab's release build and scripts/peer_service (FastAPI, "
        "orjson, numpy, OpenCV's `triangulatePoints`) answering the same "
        f"`POST /v1/triangulate` requests on loopback; median client wall time of {repeats} "
        "requests after one warm-up. Both answer the same form: the full default document "
        "(position, status, errors, depths, parallax, summary), only position and status "
        "(`options.fields`), or Arrow IPC streams both ways (pyarrow in the peer). The last "
        "ratio is against the peer's full JSON answer to the same points. The `dlt` points "
        "differ by up to 1e-4 because the two DLTs differ: OpenCV's solves the raw pixel "
        "rows, trilab's conditioned ones (docs/triangulation.md); the mid-points agree to "
        "rounding.",
        "",
        "| points | method | form | request | trilab | peer, same form | ratio | ratio to the peer's full JSON | largest position difference |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for points, method, form, size, ours, theirs, full, difference in rows:
        lines.append(
            f"| {points} | `{method}` | {form} | {size / 1e6:.1f} MB | {fmt(ours)} "
            f"| {fmt(theirs)} | {theirs / ours:.1f} | {full / ours:.1f} | {difference:.1e} |"
        )
    if memory_rows:
        lines += memory_table(memory_rows, request_bytes)
    if job:
        seconds, size, result_size = job
        lines += [
            "",
            "### A 1 000 000-point job as Arrow",
            "",
            f"`POST /v1/triangulations` with a 1 000 000-point Arrow body ({size / 1e6:.1f} MB), "
            "polling `GET /v1/jobs/{id}` every 5 ms until it succeeds, then its result as "
            f"Arrow ({result_size / 1e6:.1f} MB): {seconds:.2f} s from submission to the "
            "last byte of the result (median of three; trilab only, the peer has no jobs).",
        ]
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
    parser.add_argument("--trilab-pid", type=int)
    parser.add_argument("--peer-pid", type=int)
    args = parser.parse_args()
    memory_rows = []
    large, large_type = body(100_000, "midpoint", FULL)
    if args.trilab_pid and args.peer_pid:
        for name, url, pid in (("trilab", args.trilab, args.trilab_pid), ("peer", args.peer, args.peer_pid)):
            measured = memory(url, pid, large, large_type)
            memory_rows.append((name, measured))
            idle, one, eight, _ = measured
            print(f"{name}: idle {idle:.0f} MB, peak after one request {one:.0f} MB, after eight at once {eight:.0f} MB")
    rows = []
    peer_full = {}
    for points, method, form in CASES:
        data, content_type = body(points, method, form)
        ours, our_payload = median_time(args.trilab, data, content_type, args.repeats)
        theirs, their_payload = median_time(args.peer, data, content_type, args.repeats)
        if form == FULL:
            peer_full[(points, method)] = theirs
        full = peer_full.get((points, method), theirs)
        difference = largest_difference(our_payload, their_payload, form)
        rows.append((points, method, form, len(data), ours, theirs, full, difference))
        print(
            f"{points:>7} {method:<9} {form:<26} trilab {fmt(ours):>9}  peer {fmt(theirs):>9}  "
            f"ratio {theirs / ours:5.1f}  to the peer's full JSON {full / ours:5.1f}  "
            f"largest position difference {difference:.1e}"
        )
    million, _ = body(1_000_000, "midpoint", BINARY)
    runs = [arrow_job(args.trilab, million) for _ in range(3)]
    seconds = statistics.median(run[0] for run in runs)
    job = (seconds, len(million), len(runs[0][1]))
    print(f"1 000 000-point arrow job: {seconds:.2f} s from submission to the result read")
    section = table(rows, args.repeats, memory_rows, len(large), job)
    if not args.no_write:
        page = pathlib.Path(__file__).resolve().parents[2] / "docs" / "benchmarks.md"
        write(page, section)
        print(f"written to {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
