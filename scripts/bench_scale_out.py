#!/usr/bin/env python3
"""Scale-out benchmark: sweep throughput on the file store and on PostgreSQL with 1 and 2
replicas, and the overhead of the PostgreSQL store over the file store for a sweep and for a
job listing.

    scripts/bench_scale_out.py                 # builds and runs target/release/trilab
    scripts/bench_scale_out.py --binary PATH   # another binary (say whether it is a release)

Without --binary it runs `cargo build --release --all-features --locked --bin trilab` first
(nothing to do when up to date) and benchmarks that release binary. Starts a throwaway
cluster with scripts/ci-postgres.sh; then, --runs times, for each setup (file store with one
replica; PostgreSQL with one replica; PostgreSQL with two), on a fresh store, starts the
replicas (each with the default workers, one per core), submits --sweeps copies of the
fig3-position preset (--trials trials per configuration and level, distinct seeds) to the
first replica and times them from the first submission to the last success. Every run of
every setup must give the same result bytes. Then, once per store, --jobs one-point
triangulation jobs are stored and --requests sequential `GET /v1/jobs?limit=100` timed.
Prints each run, then a summary (medians, with the range over the runs) and the ratios;
--json writes every number. Standard library only.
"""

import argparse
import datetime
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


def median(values):
    return statistics.median(values)


def build_release():
    command = ["cargo", "build", "--release", "--all-features", "--locked", "--bin", "trilab"]
    print("$ " + " ".join(command), file=sys.stderr, flush=True)
    subprocess.run(command, cwd=ROOT, check=True)
    return os.path.join(ROOT, "target", "release", "trilab")


def fresh_store(work, server, name):
    if server is None:
        return ["--data-dir", os.path.join(work, name)]
    subprocess.run(["psql", "-q", server, "-c", f"CREATE DATABASE {name}"], check=True)
    return ["--database-url", server.rsplit("/", 1)[0] + "/" + name]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--binary", help="trilab binary (default: build the release one)")
    parser.add_argument("--sweeps", type=int, default=2)
    parser.add_argument("--trials", type=int, default=5000)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--jobs", type=int, default=500)
    parser.add_argument("--requests", type=int, default=200)
    parser.add_argument("--json", help="write every measurement to this file")
    args = parser.parse_args()
    binary = args.binary or build_release()
    version = subprocess.run([binary, "--version"], check=True, capture_output=True,
                             text=True).stdout.strip()
    profile = "release" if os.sep + "release" + os.sep in os.path.abspath(binary) else "NOT release"
    load = os.getloadavg()
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    print(f"binary: {binary} ({version}, {profile}); {os.cpu_count()} cores; load average "
          f"{load[0]:.2f} {load[1]:.2f} {load[2]:.2f}")
    # fig3-position: 3 configurations x 10 levels x --trials trials.
    units = args.sweeps * 3 * 10 * args.trials
    print(f"{args.sweeps} sweeps of fig3-position x {args.trials} trials ({units} trials), "
          f"{args.runs} runs per setup")

    work = tempfile.mkdtemp(prefix="trilab-bench.")
    os.chmod(work, 0o755)  # the cluster inside runs as the postgres user
    log = open(os.path.join(work, "replicas.log"), "w")
    cluster = os.path.join(work, "pg")
    env = subprocess.run([SCRIPT, "start", cluster], check=True, capture_output=True,
                         text=True).stdout
    server = re.search(r"TRILAB_TEST_DATABASE_URL='([^']+)'", env).group(1)
    setups = [("file store, 1 replica", "file", 1), ("PostgreSQL, 1 replica", "pg", 1),
              ("PostgreSQL, 2 replicas", "pg", 2)]
    sweep_times = {name: [] for name, _, _ in setups}
    listings = {}
    reference = None
    try:
        for run in range(args.runs):
            for n, (name, store, replicas) in enumerate(setups):
                store_args = fresh_store(work, server if store == "pg" else None,
                                         f"bench_{run}_{n}")
                children = [start_replica(binary, store_args, log) for _ in range(replicas)]
                base = children[0][1]
                try:
                    elapsed, results = sweeps(base, args.sweeps, args.trials)
                    if reference is None:
                        reference = results
                    if results != reference:
                        raise RuntimeError(f"{name}, run {run + 1}: the results differ")
                    sweep_times[name].append(elapsed)
                    print(f"run {run + 1}, {name}: {elapsed:.2f} s, {units / elapsed:.0f} "
                          "trials/s (same results)", flush=True)
                    if replicas == 1 and run == 0:
                        listings[store] = listing(base, args.jobs, args.requests)
                finally:
                    for child, _ in children:
                        child.terminate()
                        child.wait()
                if store == "file":
                    shutil.rmtree(store_args[1], ignore_errors=True)
    finally:
        subprocess.run([SCRIPT, "destroy", cluster], capture_output=True)
        log.close()
        print(f"replica logs: {os.path.join(work, 'replicas.log')}", file=sys.stderr)

    print()
    print("| setup | sweeps: median (range) | trials/s (median) |")
    print("| --- | --- | --- |")
    for name, times in sweep_times.items():
        print(f"| {name} | {median(times):.2f} s ({min(times):.2f} to {max(times):.2f}) | "
              f"{units / median(times):.0f} |")
    file_s, pg1_s, pg2_s = (median(sweep_times[name]) for name, _, _ in setups)
    print()
    print(f"sweep, PostgreSQL over the file store (1 replica): {pg1_s / file_s:.2f}x the time")
    print(f"sweep, 2 replicas over 1 (PostgreSQL): {pg1_s / pg2_s:.2f}x the throughput")
    print()
    print(f"| store | GET /v1/jobs?limit=100 of {args.jobs} jobs: mean / p50 / p99 |")
    print("| --- | --- |")
    for store, label in (("file", "file store"), ("pg", "PostgreSQL")):
        mean, p50, p99 = listings[store]
        print(f"| {label} | {mean * 1e3:.2f} / {p50 * 1e3:.2f} / {p99 * 1e3:.2f} ms |")
    print()
    print(f"listing, PostgreSQL over the file store: {listings['pg'][0] / listings['file'][0]:.2f}x "
          f"the mean, {listings['pg'][1] / listings['file'][1]:.2f}x the p50")
    if args.json:
        with open(args.json, "w") as out:
            json.dump({"binary": binary, "version": version, "profile": profile,
                       "measured_at": started, "load_average": load, "cores": os.cpu_count(),
                       "args": vars(args),
                       "trials_per_run": units, "sweep_seconds": sweep_times,
                       "listing_seconds": {k: dict(zip(("mean", "p50", "p99"), v))
                                           for k, v in listings.items()}}, out, indent=2)


if __name__ == "__main__":
    main()
