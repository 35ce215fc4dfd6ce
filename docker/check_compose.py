"""Structural checks of docker/compose.yaml and docker/nginx.conf (run by
docker/check-replicas-config.sh after the schema check).

The default profile is one trilab service on the file store; the "replicas" profile adds
PostgreSQL (named volume, healthcheck), three replicas on DATABASE_URL and nginx in front of
exactly those replicas (three as committed; any number of `replica-N` services passes, so
that a scaled-up copy can be checked too). Prints what it checked; exits 1 with every failed check listed.
"""

import re
import sys
from pathlib import Path

import yaml

def main(docker_dir: Path) -> int:
    compose = yaml.safe_load((docker_dir / "compose.yaml").read_text())
    nginx = (docker_dir / "nginx.conf").read_text()
    services = compose["services"]
    volumes = compose.get("volumes") or {}
    failures = []

    def check(condition, what):
        print(("ok   " if condition else "FAIL ") + what)
        if not condition:
            failures.append(what)

    default = sorted(n for n, s in services.items() if not s.get("profiles"))
    check(default == ["trilab"], f"the default profile is the trilab service alone ({default})")
    single = services["trilab"]
    check(
        "DATABASE_URL" not in (single.get("environment") or {}),
        "the single service uses the file store (no DATABASE_URL)",
    )
    check(
        any(str(v).startswith("trilab-data:/data") for v in single.get("volumes", [])),
        "the single service keeps /data on the named volume trilab-data",
    )

    profile = sorted(n for n, s in services.items() if "replicas" in (s.get("profiles") or []))
    replicas = [n for n in profile if re.fullmatch(r"replica-\d+", n)]
    check(len(replicas) >= 2, f"the replicas profile has several replicas ({replicas})")
    check(
        profile == sorted(["postgres", "lb", *replicas]),
        f"the replicas profile is postgres, the replicas and lb ({profile})",
    )

    postgres = services.get("postgres", {})
    check(
        re.fullmatch(r"(docker\.io/library/)?postgres:15(\..*|-.*)?", postgres.get("image", ""))
        is not None,
        f"postgres runs the official postgres:15 image ({postgres.get('image')})",
    )
    pg_volumes = [str(v).split(":")[0] for v in postgres.get("volumes", [])]
    check(
        any(v in volumes for v in pg_volumes),
        f"postgres keeps its cluster on a named volume ({pg_volumes})",
    )
    check("pg_isready" in str(postgres.get("healthcheck", {}).get("test")), "postgres has a pg_isready healthcheck")
    check(not postgres.get("ports"), "postgres is not published on the host")

    for name in replicas:
        replica = services.get(name, {})
        url = str((replica.get("environment") or {}).get("DATABASE_URL", ""))
        check(url.startswith("postgres://") and "@postgres:5432/" in url, f"{name} has DATABASE_URL on the postgres service")
        depends = replica.get("depends_on") or {}
        check(
            depends.get("postgres", {}).get("condition") == "service_healthy",
            f"{name} waits for a healthy postgres",
        )
        check(not replica.get("ports"), f"{name} is reached only through the load balancer")
        check("healthcheck" in replica and "/ready" in str(replica["healthcheck"]["test"]), f"{name} is healthy when /ready answers")

    lb = services.get("lb", {})
    check(
        any(str(v).startswith("./nginx.conf:/etc/nginx/nginx.conf") for v in lb.get("volumes", [])),
        "lb mounts docker/nginx.conf",
    )
    check(
        any(str(p).endswith(":8080") for p in lb.get("ports", [])),
        "lb publishes the API port 8080",
    )
    check(
        sorted((lb.get("depends_on") or {}).keys()) == replicas,
        "lb starts after the replicas",
    )

    upstream = re.search(r"upstream\s+trilab\s*\{(.*?)\}", nginx, re.S)
    servers = re.findall(r"^\s*server\s+([^\s;:]+):8080\b", upstream.group(1), re.M) if upstream else []
    check(sorted(servers) == replicas, f"the nginx upstream is the replicas ({servers})")
    events = re.search(r"location\s+~\s+\^/v1/jobs/\[\^/\]\+/events\$\s*\{(.*?)\}", nginx, re.S)
    check(
        events is not None and re.search(r"proxy_buffering\s+off;", events.group(1)) is not None,
        "nginx does not buffer /v1/jobs/{id}/events",
    )
    check(
        events is not None and re.search(r"proxy_read_timeout\s+\d+h;", events.group(1)) is not None,
        "nginx keeps event streams open for hours",
    )
    check(
        re.search(r"client_max_body_size\s+64m;", nginx) is not None,
        "nginx passes bodies up to trilab's 64 MiB limit",
    )

    if failures:
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parent))
