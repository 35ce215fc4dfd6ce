#!/usr/bin/env python3
"""Scale-out benchmark: sweep throughput on the file store and on PostgreSQL with 1 and 2
replicas, and the latency of a job listing on each store.

    cargo build --release --all-features
    scripts/bench_scale_out.py [--binary target/release/trilab] [--sweeps 4] [--trials 100]

Starts a throwaway cluster with scripts/ci-postgres.sh, then for each setup starts the
replicas (each with the default workers, one per core), submits --sweeps copies of the
fig3-position preset (--trials trials per configuration and level, distinct seeds) to the
first replica and times them from the first submission to the last success; checks that every
setup gives the same result bytes; then stores --jobs one-point triangulation jobs and times
--requests sequential `GET /v1/jobs?limit=100`. Standard library only.
"""

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "ci-postgres.sh")


def request(method, url, body=None):
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, method=method)
    if data is not None:
        req.add_header("content-type", "application/json")
    with urllib.request.urlopen(req, timeout=600) as response:
        return response.status, response.read()


def start_replica(binary, store_args, log):
    child = subprocess.Popen(
        [binary, "serve", "--bind", "127.0.0.1:0", "--max-queued-jobs", "100000"] + store_args,
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env={**os.environ, "NO_COLOR": "1"},
        text=True)
    for line in child.stdout:
        log.write(line)
        match = re.search(r"address=(\S+)", line)
        if match:
            # Keep draining the log so the replica never blocks on a full pipe.
            subprocess.Popen(["cat"], stdin=child.stdout, stdout=log)
            return child, "http://" + match.group(1)
    raise RuntimeError("the replica did not start: see the log")


def wait_finished(base, ids):
    pending = set(ids)
    while pending:
        for job_id in list(pending):
            _, body = request("GET", f"{base}/v1/jobs/{job_id}")
            status = json.loads(body)["status"]
            if status in ("failed", "cancelled"):
                raise RuntimeError(f"job {job_id} {status}")
            if status == "succeeded":
                pending.discard(job_id)
        time.sleep(0.05)


def sweeps(base, count, trials):
    start = time.monotonic()
    ids = []
    for i in range(count):
        _, body = request("POST", f"{base}/v1/experiments",
                          {"preset": "fig3-position", "trials": trials, "seed": 1000 + i})
        ids.append(json.loads(body)["id"])
    wait_finished(base, ids)
    elapsed = time.monotonic() - start
    results = [request("GET", f"{base}/v1/jobs/{i}/result")[1] for i in ids]
    return elapsed, results


def listing(base, jobs, requests):
    point = {"observations": [{"camera": 0, "pixel": [320.0, 240.0]},
                              {"camera": 1, "pixel": [300.0, 240.0]}]}
    camera = lambda c: {"intrinsics": {"fx": 300.0, "fy": 300.0, "cx": 320.0, "cy": 240.0},
                        "rotation": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "center": [c, 0.0, -5.0]}
    body = {"cameras": [camera(0), camera(1)], "points": [point]}
    ids = [json.loads(request("POST", f"{base}/v1/triangulations", body)[1])["id"]
           for _ in range(jobs)]
    wait_finished(base, ids[-1:])
    times = []
    for _ in range(requests):
        start = time.monotonic()
        request("GET", f"{base}/v1/jobs?limit=100")
        times.append(time.monotonic() - start)
    times.sort()
    return statistics.mean(times), times[len(times) // 2], times[int(len(times) * 0.99)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "trilab"))
    parser.add_argument("--sweeps", type=int, default=4)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--jobs", type=int, default=1000)
    parser.add_argument("--requests", type=int, default=200)
    args = parser.parse_args()

    work = tempfile.mkdtemp(prefix="trilab-bench.")
    os.chmod(work, 0o755)  # the cluster inside runs as the postgres user
    log = open(os.path.join(work, "replicas.log"), "w")
    cluster = os.path.join(work, "pg")
    env = subprocess.run([SCRIPT, "start", cluster], check=True, capture_output=True,
                         text=True).stdout
    server = re.search(r"TRILAB_TEST_DATABASE_URL='([^']+)'", env).group(1)
    reference = None
    try:
        setups = [("file store, 1 replica", "file", 1), ("PostgreSQL, 1 replica", "pg", 1),
                  ("PostgreSQL, 2 replicas", "pg", 2)]
        for n, (name, store, replicas) in enumerate(setups):
            if store == "file":
                store_args = ["--data-dir", os.path.join(work, f"data{n}")]
            else:
                database = f"bench{n}"
                subprocess.run(["psql", "-q", server, "-c", f"CREATE DATABASE {database}"],
                               check=True)
                store_args = ["--database-url", server.rsplit("/", 1)[0] + "/" + database]
            children = [start_replica(args.binary, store_args, log) for _ in range(replicas)]
            base = children[0][1]
            try:
                elapsed, results = sweeps(base, args.sweeps, args.trials)
                if reference is None:
                    reference = results
                same = "same results" if results == reference else "RESULTS DIFFER"
                # fig3-position: 3 configurations x 10 levels x --trials trials.
                units = args.sweeps * 3 * 10 * args.trials
                print(f"{name}: {args.sweeps} sweeps in {elapsed:.2f} s, "
                      f"{units / elapsed:.0f} trials/s ({same})")
                if replicas == 1:
                    mean, p50, p99 = listing(base, args.jobs, args.requests)
                    print(f"{name}: GET /v1/jobs?limit=100 of {args.jobs} jobs: mean "
                          f"{mean * 1e3:.2f} ms, p50 {p50 * 1e3:.2f} ms, p99 {p99 * 1e3:.2f} ms")
            finally:
                for child, _ in children:
                    child.terminate()
                    child.wait()
    finally:
        subprocess.run([SCRIPT, "destroy", cluster], capture_output=True)
        log.close()
        print(f"replica logs: {os.path.join(work, 'replicas.log')}", file=sys.stderr)
        shutil.rmtree(os.path.join(work, "data0"), ignore_errors=True)


if __name__ == "__main__":
    main()
