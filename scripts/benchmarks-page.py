#!/usr/bin/env python3
"""Writes docs/benchmarks.md from criterion's output and the comparison scripts' JSON.

    scripts/benchmarks-page.py [--criterion target/criterion] [--out docs/benchmarks.md]
        [--opencv FILE] [--scale-out FILE] [--load-test FILE] [--soak FILE]
        [--command TEXT] [--load TEXT]
    scripts/benchmarks-page.py --soak FILE --section   # the soak section alone, to stdout
    scripts/benchmarks-page.py --group linf --section  # criterion groups alone, to stdout

Reads every target/criterion/**/new/benchmark.json with its estimates.json (criterion's
median and its 95 % confidence interval, per iteration) and writes one table per benchmark
group, with per-element times where the group declares a throughput. Optional inputs:
--opencv, the JSON of `scripts/bench_opencv.py --json`; --scale-out, the JSON of
`scripts/bench_scale_out.py --json`; --load-test, the text output of `scripts/load-test.sh`
(wrk); --soak, the JSON of `scripts/soak.py --json` (--section prints that section alone,
without criterion's results, for a page whose other figures are kept); --group NAME
--section, likewise, prints the sections of the named criterion groups alone (with the
load average, given --load), for one bench run after the page's. The page states the machine (CPU model, logical CPUs, memory, kernel, rustc), when
each group was measured (the modification time of its estimates) and, given --load, the
load average before the run. `scripts/benchmarks.sh` runs everything and then this script;
the page says which command produced it. The peer comparison section that
`scripts/compare-peer.sh` writes is kept from the page being replaced. Standard library only.
"""

import argparse
import datetime
import json
import os
import pathlib
import platform
import re
import subprocess
import sys

# What each benchmark group measures (the bench files' own descriptions, shortened); a group
# not listed here gets a table without a description.
GROUPS = {
    "two_view_ns_per_point": (
        "benches/triangulation.rs",
        "One point per iteration, two views, one thread; 1024 seeded scenes with 1 px noise "
        "cycled through.",
    ),
    "three_view_ns_per_point": (
        "benches/triangulation.rs",
        "As above with three views, for the methods that take more than two.",
    ),
    "ten_view_ns_per_point": (
        "benches/triangulation.rs",
        "As above with ten views.",
    ),
    "linf": (
        "benches/linf.rs",
        "`l2`, `linf` (the local path with its optimality check) and `angular-linf` on 1000 "
        "seeded three-view points per iteration (1 px noise), and the bisection path alone "
        "(`linf_by_bisection`, Clarabel) on 50, one thread.",
    ),
    "l2_certificate": (
        "benches/linf.rs",
        "The L2 global-minimum certificate alone (`certifies_global_l2`, the `View` list "
        "included) at each point's `l2` optimum, and the whole of `l2`, on 1000 seeded points "
        "per iteration (1 px noise) with 3 and 10 views, one thread.",
    ),
    "bundle_adjustment": (
        "benches/bundle_adjustment.rs",
        "One adjustment to convergence from a perturbed start, default options: 3 cameras x "
        "20 points, every point in every view (one chunk, the calling thread); 11 cameras x "
        "5000 points, each in 2 to 5 neighbouring views, 17377 observations (Fountain-P11's "
        "size and track lengths, rayon's pool).",
    ),
    "batch_million_two_view_midpoint": (
        "benches/triangulation.rs",
        "One million two-view tracks over a ring of 16 cameras, `midpoint`, on rayon's pool "
        "(every core): `triangulate_positions` (positions only) and `triangulate_tracks` "
        "(with the per-point diagnostics).",
    ),
    "exact_triangulation": (
        "benches/triangulation_exact.rs",
        "The exact methods on 1000 seeded points per iteration (depth 2 to 50, focal 300 to "
        "1500 px, 1 px noise), one thread.",
    ),
    "real_roots": (
        "benches/triangulation_exact.rs",
        "`geometry::polynomial::real_roots` on 1000 random polynomials per iteration.",
    ),
    "sfm": (
        "benches/sfm.rs",
        "Structure from motion on one thread, 64 seeded 20-point scenes with 1 px noise cycled "
        "through: the minimal five-point solve, the two-view pipeline with every method, the "
        "three-camera viewing graph and pipeline.",
    ),
    "api": (
        "benches/api.rs",
        "`POST /v1/triangulate` end to end on loopback (in-process server, reqwest client): "
        "100 000 two-view points with `midpoint` (the full JSON document, `?fields=position,status`, "
        "Arrow IPC both ways), and one point per request (latency).",
    ),
    "api_stages_100k": (
        "benches/api_stages.rs",
        "The stages of the 100 000-point request one by one, in-process without HTTP: parsing "
        "the JSON body (the route's parallel split, and serde_json alone on one thread) or the "
        "Arrow body, triangulating with every diagnostic, and writing the response as JSON "
        "(every field, or position and status) or as Arrow.",
    ),
    "camera_models": (
        "benches/camera_models.rs",
        "Undistortion (`cam_from_img`, iterative and round-trip checked) and projection "
        "(`img_from_cam`) of 1000 pixels spread over the image, per model, one thread.",
    ),
    "lenses_two_view_opencv": (
        "benches/lenses.rs",
        "256 two-view points with diagnostics through two OPENCV cameras "
        "(`triangulate_tracks_through_lenses`) beside the same points through pinhole cameras "
        "of the same `K` and poses, `midpoint` and `l2`, one thread.",
    ),
    "colmap": (
        "benches/io.rs",
        "Reading a binary COLMAP model of 100 images and 100 000 points (400 000 keypoints) "
        "with every cross-check.",
    ),
    "export": (
        "benches/io.rs",
        "Writing 1 000 000 points as binary PLY, ASCII PLY and CSV.",
    ),
    "features": (
        "benches/features.rs",
        "SIFT on a 768 x 512 image and matching of the Fountain-P11 test pair.",
    ),
}

# The per-point groups of the triangulation bench, gathered into one table by method.
PER_POINT = [("2 views", "two_view_ns_per_point"), ("3 views", "three_view_ns_per_point"),
             ("10 views", "ten_view_ns_per_point")]


def seconds(ns):
    """A duration in nanoseconds as text with three significant digits and a unit."""
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("us", 1e3), ("ns", 1.0)):
        if abs(ns) >= scale or unit == "ns":
            return f"{ns / scale:#.3g}".rstrip(".") + f" {unit}"


def count(n):
    """An integer with thin groups of three digits: 1 000 000."""
    return f"{n:,.0f}".replace(",", " ")


def span(first, last):
    """A time range in UTC, the date written once when both ends share it."""
    text = first.strftime("%Y-%m-%d %H:%M")
    if last - first >= datetime.timedelta(minutes=1):
        text += last.strftime(" to %H:%M") if last.date() == first.date() else \
            last.strftime(" to %Y-%m-%d %H:%M")
    return text + " UTC"


def interval(estimate, divisor=1.0):
    ci = estimate["confidence_interval"]
    return f"{seconds(ci['lower_bound'] / divisor)} to {seconds(ci['upper_bound'] / divisor)}"


def utc(timestamp):
    return datetime.datetime.fromtimestamp(timestamp, datetime.timezone.utc)


def read_criterion(root):
    """Every benchmark with a `new` estimate, in the order criterion ran them (the order of
    the bench files' code: each estimate is written when its benchmark ends)."""
    benches = []
    for meta_path in sorted(root.glob("**/new/benchmark.json")):
        estimates_path = meta_path.with_name("estimates.json")
        if not estimates_path.exists():
            continue
        meta = json.loads(meta_path.read_text())
        estimates = json.loads(estimates_path.read_text())
        name = " / ".join(part for part in (meta.get("function_id"), meta.get("value_str"))
                          if part) or meta.get("full_id", meta_path.parent.parent.name)
        throughput = meta.get("throughput") or {}
        elements = throughput.get("Elements")
        benches.append({
            "group": meta["group_id"],
            "name": name,
            "full_id": meta.get("full_id", name),
            "median": estimates["median"],
            "elements": elements,
            "bytes": throughput.get("Bytes"),
            "measured": utc(estimates_path.stat().st_mtime),
        })
    return sorted(benches, key=lambda b: b["measured"])


def machine():
    cpu, logical = "unknown", os.cpu_count()
    try:
        info = pathlib.Path("/proc/cpuinfo").read_text()
        models = re.findall(r"^model name\s*:\s*(.+)$", info, re.M)
        if models:
            cpu = models[0].strip()
        logical = len(re.findall(r"^processor\s*:", info, re.M)) or logical
        sockets_cores = set(zip(re.findall(r"^physical id\s*:\s*(\d+)", info, re.M),
                                re.findall(r"^core id\s*:\s*(\d+)", info, re.M)))
    except OSError:
        sockets_cores = set()
    memory = "unknown"
    try:
        meminfo = pathlib.Path("/proc/meminfo").read_text()
        kib = int(re.search(r"^MemTotal:\s*(\d+) kB", meminfo, re.M).group(1))
        memory = f"{kib / 1024 / 1024:.1f} GiB"
    except (OSError, AttributeError):
        pass
    try:
        rustc = subprocess.run(["rustc", "--version"], capture_output=True, text=True,
                               check=True).stdout.strip()
        # "rustc 1.95.0 (<commit> 2026-04-14)": the version and its date are enough.
        rustc = re.sub(r"\(([0-9a-f]{7,40}) ", "(", rustc)
    except (OSError, subprocess.CalledProcessError):
        rustc = "unknown"
    cores = f"{logical} logical"
    if sockets_cores:
        cores += f" ({len(sockets_cores)} physical)"
    return [("CPU", cpu), ("cores", cores), ("memory", memory),
            ("OS", f"{platform.system()} {platform.release()}"), ("rustc", rustc)]


def crate_version():
    cargo = pathlib.Path(__file__).resolve().parent.parent / "Cargo.toml"
    match = re.search(r'^version\s*=\s*"([^"]+)"', cargo.read_text(), re.M)
    return match.group(1) if match else "unknown"


def table(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return lines


def group_section(group, benches, load=None):
    """One group's table; given `load` (a group measured apart from the page's run), the
    load average before its run and whether the cores were shared."""
    source, description = GROUPS.get(group, (None, None))
    when = span(min(b["measured"] for b in benches), max(b["measured"] for b in benches))
    lines = [f"### `{group}`", ""]
    if description:
        lines += [f"{description} Source: `{source}`.", ""]
    if load is None:
        lines += [f"Measured {when}.", ""]
    else:
        cores = os.cpu_count() or 1
        shared = float(load.split()[0]) > cores / 2
        lines += [f"Measured {when}, apart from the rest of the page, load average {load} "
                  "(1, 5, 15 min) before the run"
                  + (f": other work shared the {cores} cores, so the times are upper bounds "
                     "of what the code takes on an idle machine." if shared else "."), ""]
    if any(b["elements"] for b in benches):
        header = ["benchmark", "elements per iteration", "median per element",
                  "95 % interval per element", "median per iteration"]
        rows = [[f"`{b['name']}`", count(b["elements"] or 1),
                 seconds(b["median"]["point_estimate"] / (b["elements"] or 1)),
                 interval(b["median"], b["elements"] or 1),
                 seconds(b["median"]["point_estimate"])]
                for b in benches]
    else:
        header = ["benchmark", "median", "95 % interval"]
        rows = [[f"`{b['name']}`", seconds(b["median"]["point_estimate"]), interval(b["median"])]
                for b in benches]
    return lines + table(header, rows) + [""]


def per_point_section(by_group):
    present = [(label, group) for label, group in PER_POINT if group in by_group]
    if not present:
        return []
    medians = {label: {b["name"]: b["median"]["point_estimate"] for b in by_group[group]}
               for label, group in present}
    methods = list(dict.fromkeys(name for label, _ in present for name in medians[label]))
    rows = [[f"`{method}`"] + [seconds(medians[label][method]) if method in medians[label]
                                else "" for label, _ in present]
            for method in methods]
    return (["## Triangulation per point, by method", "",
             "Criterion's medians of the per-point groups below (`benches/triangulation.rs`), "
             "one thread; an empty cell is a method that takes exactly two views.", ""]
            + table(["method"] + [label for label, _ in present], rows) + [""])


def opencv_section(path, by_group):
    data = json.loads(path.read_text())
    lines = ["## OpenCV, the same points", "",
             f"`scripts/bench_opencv.py` (OpenCV {data['opencv_version']}, numpy "
             f"{data['numpy_version']}, one thread), measured {data['measured_at']} with load "
             f"average {data['load_average'][0]:.2f}: {count(data['points'])} two-view points "
             "built like trilab's batch benchmark; `correctMatches` timed on the first "
             f"{count(data['correct_points'])} and scaled. `correctMatches` returns corrected "
             "pixels only, no 3D point.", ""]
    two_view = {b["name"]: b["median"]["point_estimate"]
                for b in by_group.get("two_view_ns_per_point", [])}
    rows = []
    for cv_name, key, methods in (("triangulatePoints", "triangulatePoints_ns_per_point",
                                   ("midpoint", "dlt")),
                                  ("correctMatches", "correctMatches_ns_per_point",
                                   ("l2", "lindstrom"))):
        cv_ns = data[key]
        for method in methods:
            trilab = two_view.get(method)
            rows.append([f"`{cv_name}`", seconds(cv_ns), f"`{method}`",
                         seconds(trilab) if trilab else "not measured",
                         f"{cv_ns / trilab:.1f}x" if trilab else ""])
    lines += table(["OpenCV", "per point", "trilab method", "trilab per point (criterion median)",
                    "OpenCV / trilab"], rows)
    batch = {b["name"]: b["median"]["point_estimate"]
             for b in by_group.get("batch_million_two_view_midpoint", [])}
    if "triangulate_positions" in batch and data["points"] == 1_000_000:
        ratio = data["triangulatePoints_ns_per_point"] * 1e6 / batch["triangulate_positions"]
        lines += ["", f"`triangulatePoints` on one thread over trilab's "
                  f"`triangulate_positions` on every core, one million points: {ratio:.1f}x."]
    return lines + [""]


def median(values):
    values = sorted(values)
    n = len(values)
    return values[n // 2] if n % 2 else (values[n // 2 - 1] + values[n // 2]) / 2


def scale_out_section(path):
    data = json.loads(path.read_text())
    trials = data["trials_per_run"]
    load = data["load_average"]
    lines = ["## Scale-out: sweeps on the file store and on PostgreSQL", "",
             f"`scripts/bench_scale_out.py` ({data['profile']} binary, {data['version']}, "
             f"{data['cores']} cores, load average {load[0]:.2f} at the start): "
             f"{data['args']['sweeps']} `fig3-position` sweeps, {count(trials)} trials per run, "
             f"{data['args']['runs']} runs per setup, every run giving the same result bytes."]
    if data.get("measured_at"):
        lines[-1] += f" Measured {data['measured_at']}."
    lines.append("")
    rows = []
    for setup, times in data["sweep_seconds"].items():
        m = median(times)
        rows.append([setup, f"{m:.2f} s ({min(times):.2f} to {max(times):.2f})",
                     count(trials / m)])
    lines += table(["setup", "sweeps: median (range)", "trials/s"], rows) + [""]
    listing = data.get("listing_seconds", {})
    if listing:
        lines += [f"`GET /v1/jobs?limit=100` of {data['args']['jobs']} stored jobs, "
                  f"{data['args']['requests']} sequential requests:", ""]
        names = {"file": "file store", "pg": "PostgreSQL"}
        lines += table(["store", "mean", "p50", "p99"],
                       [[names.get(store, store)] + [seconds(v[k] * 1e9)
                                                     for k in ("mean", "p50", "p99")]
                        for store, v in listing.items()]) + [""]
    return lines


def load_test_section(path):
    text = path.read_text()
    lines = ["## Load test: one-point requests with wrk", ""]
    header = re.search(r"Running (\S+) test @ (\S+)\s+(\d+) threads? and (\d+) connections", text)
    rate = re.search(r"Requests/sec:\s*([\d.]+)", text)
    load = re.search(r"load average before: ([\d.]+)", text)
    if not (header and rate):
        return lines + [f"`{path}` holds no wrk summary.", ""]
    lines += [f"`scripts/load-test.sh`: wrk, {header.group(3)} thread(s), {header.group(4)} "
              f"connections, {header.group(1)}, one-point `POST /v1/triangulate` (`midpoint`) "
              "against the release binary on the same machine (client and server share the "
              "cores)" + (f"; load average {load.group(1)} before." if load else "."), ""]
    rows = [["requests/s", count(float(rate.group(1)))]]
    for pct in ("50", "90", "99"):
        match = re.search(rf"^\s*{pct}(?:\.0+)?%\s+(\S+)", text, re.M)
        if match:
            rows.append([f"latency p{pct}", match.group(1)])
    return lines + table(["", "measured"], rows) + [""]


SOAK_KINDS = ["small", "large", "submit_triangulation", "submit_experiment", "events",
              "result", "delete", "gone", "list"]


def soak_section(path):
    data = json.loads(path.read_text())
    args, memory, totals = data["args"], data["memory"], data["totals"]
    samples = data["samples"]
    start, end = data["load_average_start"], data["load_average_end"]
    server_cpu = [s["server_cpu_percent"] for s in samples if "server_cpu_percent" in s]
    client_cpu = [s["client_cpu_percent"] for s in samples]
    large = ", ".join("`" + ", ".join(m) + "`" for m in data["mix"]["large_methods"])
    lines = ["## Soak: mixed traffic with the memory watched", ""]
    lines += [
        f"`scripts/soak.sh` (trilab {data['version']}, release binary), started "
        f"{data['started_at']}, {data['duration_s']:.0f} s. At once, each client on its own "
        f"kept-alive connection sending its next request when the last is answered: "
        f"{args['small_workers']} clients of one-point `POST /v1/triangulate` (`midpoint`); "
        f"{args['large_workers']} of {count(args['large_points'])}-point ones (methods "
        f"cycling through {large}; {args['large_pause']} s pause); {args['job_workers']} "
        f"submitting alternately a {count(args['job_points'])}-point triangulation job and a "
        f"`fig3-position` experiment of {data['mix']['experiment']['trials']} trials, each "
        f"followed over its event stream to the end, its result read and checked, the job "
        f"deleted and its `GET` checked to be 404 (so the store holds at most one job per "
        f"client); {args['list_workers']} paging through `GET /v1/jobs` ({args['list_pause']} s "
        "pause). Every answer's status is checked, and each triangulation's summaries.", ""]
    cores = data.get("cores") or os.cpu_count() or 1
    lines += [
        f"**Machine load**: client and server share the {cores} cores of the machine above, "
        f"with whatever else ran: load average {start[0]:.2f} {start[1]:.2f} {start[2]:.2f} at "
        f"the start, {end[0]:.2f} {end[1]:.2f} {end[2]:.2f} at the end (the soak's own client and "
        f"server threads count in it). The Python client "
        f"took {median(client_cpu):.0f} % of a core (median of the 10 s windows), the server "
        f"{median(server_cpu):.0f} %"
        + (" (of 200 % for two cores)" if cores == 2 else "")
        + ". Throughput and latency are those of this machine under this load (a request "
        "waits for a core as much as for the server); the memory figures depend on how many "
        "requests are in flight, which the number of clients bounds, more than on the speed.",
        ""]
    verdict = "passed" if data["passed"] else "failed"
    requests = sum(t["requests"] for t in totals.values())
    lines += [f"Result: **{verdict}**: {count(requests)} requests, "
              f"{count(requests / data['duration_s'])} per second ({data['errors']} errors, "
              f"{data['server_errors']} 5xx"
              + (f"; {'; '.join(data['failures'][:5])}" if data["failures"] else "") + ").",
              ""]
    rows = []
    for kind in SOAK_KINDS + [k for k in totals if k not in SOAK_KINDS]:
        if kind not in totals:
            continue
        t = totals[kind]
        label = data["mix"]["kinds"].get(kind, kind)
        if kind == "large":
            label += f" ({count(args['large_points'])} points)"
        errors = ", ".join(f"{s}: {n}" for s, n in t["errors"].items()) or "0"
        ms = lambda v: "" if v is None else seconds(v * 1e6)  # noqa: E731
        rows.append([label, count(t["requests"]), f"{t['rate_per_s']:.1f}", ms(t["p50_ms"]),
                     ms(t["p99_ms"]), ms(t["max_ms"]), errors])
    lines += ["Over the whole run (latency from the request sent to the answer read; for the "
              "event stream, to its `end`):", ""]
    lines += table(["request", "count", "per s", "p50", "p99", "max", "errors"], rows) + [""]
    if "slope_mib_per_min" in memory:
        lines += [
            f"Memory (VmRSS, read every 0.25 s), after the warm-up of {memory['warm_up_s']:.0f} s: "
            f"least-squares slope **{memory['slope_mib_per_min']:+.2f} MiB/min** (limit "
            f"{memory['max_slope_mib_per_min']}); peak {memory['after_max_mib']:.0f} MiB against "
            f"the warm-up's peak {memory['warm_up_max_mib']:.0f} MiB, "
            f"**{memory['growth_mib']:+.1f} MiB** (limit {memory['max_growth_mib']}); lowest "
            f"{memory['after_min_mib']:.0f} MiB, {memory['end_mib']:.0f} MiB at the end. Open "
            f"descriptors: at most {memory['fds_warm_up_max']} during the warm-up, "
            f"{memory['fds_after_max']} after it. "
            + ("Memory and descriptors are flat by these limits."
               if memory.get("flat") and memory.get("fds_flat")
               else "**Not flat** by these limits."), ""]
    shutdown = data.get("shutdown") or {}
    if shutdown:
        lines += [f"After the run the server exited with status {shutdown.get('exit_status')} "
                  f"{shutdown.get('seconds', '?')} s after SIGTERM, having logged "
                  f"{shutdown.get('log_warnings', 0)} warnings and "
                  f"{len(shutdown.get('log_errors', []))} errors (`RUST_LOG=warn`).", ""]
    group = max(1, -(-len(samples) // 10))
    rows, begin = [], 0.0
    for i in range(0, len(samples), group):
        chunk = samples[i:i + group]
        end_t = chunk[-1]["t"]
        requests = sum(sum(s["requests"].values()) for s in chunk)
        errors = sum(n for s in chunk for by in s["errors"].values() for n in by.values())

        def p(kind, key, pick):
            values = [s["latency_ms"][kind][key] for s in chunk
                      if s["latency_ms"][kind][key] is not None]
            return seconds(pick(values) * 1e6) if values else ""
        rss = [s for s in chunk if "rss_mib" in s]
        rows.append([
            f"{begin:.0f} to {end_t:.0f}", count(requests / (end_t - begin)), str(errors),
            f"{p('small', 'p50_ms', median)} / {p('small', 'p99_ms', max)}",
            f"{p('large', 'p50_ms', median)} / {p('large', 'p99_ms', max)}",
            p("events", "p50_ms", median),
            (f"{min(s['rss_min_mib'] for s in rss):.0f} to {max(s['rss_max_mib'] for s in rss):.0f}"
             f" ({rss[-1]['rss_mib']:.0f})") if rss else "",
            str(max(s["fds"] for s in rss)) if rss else "",
            f"{median([s['server_cpu_percent'] for s in rss]):.0f}" if rss else "",
            f"{chunk[-1]['load_1m']:.2f}",
            str(max((s["jobs_stored"] or 0) for s in chunk)),
        ])
        begin = end_t
    lines += [f"The 10 s samples, {group} to a row: requests per second over the row, "
              "errors, latency (p50 the median of the windows' p50, p99 the highest "
              "window p99), RSS lowest to highest reading (last), most descriptors open, the "
              "server's CPU (median window, % of one core), the 1 min load average at the "
              "row's end and the most jobs stored:", ""]
    lines += table(["s", "req/s", "errors", "small p50 / p99", "large p50 / p99",
                    "job events p50", "RSS MiB", "fds", "server CPU %", "load", "jobs"], rows)
    return lines + [""]


PEER_BEGIN = "<!-- peer comparison: begin"
PEER_END = "<!-- peer comparison: end -->"


def kept_peer_section(page):
    """The peer comparison of the page being replaced (scripts/compare-peer.sh writes it,
    with its own date, between its markers), kept as it is; empty when there is none."""
    if not page.exists():
        return ""
    text = page.read_text()
    if PEER_BEGIN not in text or PEER_END not in text:
        return ""
    start = text.index(PEER_BEGIN)
    return text[start:text.index(PEER_END, start) + len(PEER_END)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--criterion", type=pathlib.Path, default=pathlib.Path("target/criterion"))
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("docs/benchmarks.md"))
    parser.add_argument("--opencv", type=pathlib.Path)
    parser.add_argument("--scale-out", type=pathlib.Path)
    parser.add_argument("--load-test", type=pathlib.Path)
    parser.add_argument("--soak", type=pathlib.Path)
    parser.add_argument("--section", action="store_true",
                        help="with --soak or --group: print those sections alone and write "
                             "nothing")
    parser.add_argument("--group", action="append", default=[],
                        help="with --section: a criterion group to print (repeatable)")
    parser.add_argument("--command", default="scripts/benchmarks.sh",
                        help="the command that produced the measurements, for the header")
    parser.add_argument("--load", help="the load average (1, 5, 15 min) before the run")
    args = parser.parse_args()
    if args.section:
        if args.soak is None and not args.group:
            parser.error("--section renders the --soak section or --group sections: give one")
        lines = []
        if args.group:
            by_group = {}
            for bench in read_criterion(args.criterion):
                by_group.setdefault(bench["group"], []).append(bench)
            absent = [g for g in args.group if g not in by_group]
            if absent:
                sys.exit(f"no criterion results of {', '.join(absent)} under {args.criterion}")
            for group in args.group:
                lines += group_section(group, by_group[group], args.load)
        if args.soak is not None:
            lines += soak_section(args.soak)
        print("\n".join(lines).rstrip("\n"))
        return

    benches = read_criterion(args.criterion)
    if not benches:
        sys.exit(f"no criterion results under {args.criterion}: run `cargo bench` first")
    by_group = {}
    for bench in benches:
        by_group.setdefault(bench["group"], []).append(bench)
    known = [g for g in GROUPS if g in by_group]
    order = known + sorted(g for g in by_group if g not in GROUPS)

    first = min(b["measured"] for b in benches)
    last = max(b["measured"] for b in benches)
    lines = [
        "# Benchmarks",
        "",
        f"<!-- Generated by `{args.command}` (scripts/benchmarks-page.py). Do not edit by "
        "hand: run the command again. -->",
        "",
        f"Generated by `{args.command}`. Every figure below comes from that run, on the "
        "machine below; compare figures within this page, not with another machine's. Times "
        "are criterion's median with its 95 % confidence interval.",
        "",
        f"Criterion measured {span(first, last)}; trilab {crate_version()}, bench profile "
        "(`cargo bench`: optimised, as the release build).",
        "",
    ]
    facts = machine()
    if args.load:
        facts.append(("load average before the run (1, 5, 15 min)", args.load))
        cores = os.cpu_count() or 1
        if float(args.load.split()[0]) > cores:
            lines += [f"**The machine was loaded** (load average {args.load.split()[0]} on "
                      f"{cores} logical CPUs): other work shared the cores, so the times below "
                      "are upper bounds of what the code takes on an idle machine.", ""]
    lines += ["## Machine", ""] + table(["", ""], [[k, v] for k, v in facts]) + [""]
    lines += per_point_section(by_group)
    lines += ["## Criterion groups", ""]
    for group in order:
        lines += group_section(group, by_group[group])
    missing = [g for g in GROUPS if g not in by_group]
    for path, section in ((args.opencv, opencv_section), (args.scale_out, scale_out_section),
                          (args.load_test, load_test_section), (args.soak, soak_section)):
        if path is not None and path.exists():
            lines += section(path, by_group) if section is opencv_section else section(path)
    not_run = []
    if missing:
        not_run.append("criterion groups " + ", ".join(f"`{g}`" for g in missing)
                       + " (`cargo bench --all-features`)")
    for path, name in ((args.opencv, "the OpenCV comparison (`scripts/bench_opencv.py`)"),
                       (args.scale_out, "the scale-out benchmark (`scripts/bench_scale_out.py`)"),
                       (args.load_test, "the wrk load test (`scripts/load-test.sh`)"),
                       (args.soak, "the soak test (`scripts/soak.sh`)")):
        if path is None or not path.exists():
            not_run.append(name)
    if not_run:
        lines += ["## Not in this run", ""] + [f"- {item}" for item in not_run] + [""]
    peer = kept_peer_section(args.out)
    if peer:
        lines += [peer, ""]
    args.out.write_text("\n".join(lines).rstrip("\n") + "\n")
    print(f"wrote {args.out}: {len(benches)} benchmarks in {len(by_group)} groups")


if __name__ == "__main__":
    main()
