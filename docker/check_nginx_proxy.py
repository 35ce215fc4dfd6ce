"""Runs nginx with docker/nginx.conf in front of stand-in replicas and checks that it
balances, fails over and streams server-sent events (run by
docker/check-replicas-config.sh inside a private network namespace whose /etc/hosts maps
replica-N to 127.0.1.N).

replica-1 and replica-2 answer; the others (replica-3 as committed) are down: nothing
listens. The stand-ins answer
GET /health with their name and the proxied headers, and GET /v1/jobs/{id}/events with a
server-sent event stream of two events 1.5 s apart.

Usage: python3 check_nginx_proxy.py WORK_DIR NGINX   (WORK_DIR holds nginx-run.conf)
"""

import gzip
import http.client
import json
import subprocess
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

LISTEN = ("127.0.0.1", 18080)
LIVE = {"replica-1": "127.0.1.1", "replica-2": "127.0.1.2"}
EVENT_GAP_S = 1.5


def stand_in(name):
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def log_message(self, *args):
            pass

        def do_GET(self):
            if self.path.endswith("/events"):
                self.send_response(200)
                self.send_header("Content-Type", "text/event-stream")
                self.send_header("Cache-Control", "no-cache")
                self.send_header("Transfer-Encoding", "chunked")
                self.end_headers()
                for i, gap in enumerate([0.0, EVENT_GAP_S]):
                    time.sleep(gap)
                    self.chunk(f"event: progress\ndata: {{\"n\": {i}}}\n\n".encode())
                self.chunk(b"")
                return
            body = json.dumps(
                {
                    "replica": name,
                    "host": self.headers.get("Host"),
                    "forwarded_for": self.headers.get("X-Forwarded-For"),
                    "request_id": self.headers.get("X-Request-Id"),
                }
            ).encode()
            self.send_response(200)
            self.send_header("Content-Type", "application/json")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def do_POST(self):
            received = self.rfile.read(int(self.headers.get("Content-Length", "0")))
            body = json.dumps(
                {
                    "replica": name,
                    "headers": {
                        h: self.headers.get(h)
                        for h in ("Authorization", "Idempotency-Key", "Content-Encoding",
                                  "Accept", "Accept-Encoding", "X-Request-Id")
                    },
                    "body": received.hex(),
                }
            ).encode()
            self.send_response(202)
            self.send_header("Content-Type", "application/json")
            self.send_header("Location", "/v1/jobs/0c5e")
            self.send_header("Retry-After", "7")
            self.send_header("X-Request-Id", self.headers.get("X-Request-Id", ""))
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def chunk(self, data):
            self.wfile.write(f"{len(data):x}\r\n".encode() + data + b"\r\n")
            self.wfile.flush()

    return Handler


def main(work, nginx):
    failures = []

    def check(condition, what):
        print(("ok   " if condition else "FAIL ") + what)
        if not condition:
            failures.append(what)

    servers = []
    for name, address in LIVE.items():
        server = ThreadingHTTPServer((address, 8080), stand_in(name))
        threading.Thread(target=server.serve_forever, daemon=True).start()
        servers.append(server)
    # nginx logs every refused connection to the dead replica: shown only on failure.
    errors = open(work / "nginx-errors.log", "w+")
    proxy = subprocess.Popen(
        [nginx, "-c", str(work / "nginx-run.conf"), "-p", str(work), "-g", "daemon off;"],
        stdout=subprocess.DEVNULL,
        stderr=errors,
    )
    try:
        deadline = time.monotonic() + 10
        while True:
            try:
                http.client.HTTPConnection(*LISTEN, timeout=1).connect()
                break
            except OSError:
                if time.monotonic() > deadline or proxy.poll() is not None:
                    raise SystemExit("nginx did not start listening")
                time.sleep(0.1)

        answered = []
        for _ in range(12):
            connection = http.client.HTTPConnection(*LISTEN, timeout=10)
            connection.request("GET", "/health", headers={"Host": "trilab.example"})
            response = connection.getresponse()
            answered.append((response.status, json.loads(response.read())))
        check(all(status == 200 for status, _ in answered), "12 requests answered with replica-3 down")
        names = {body["replica"] for _, body in answered}
        check(names == set(LIVE), f"requests spread over the live replicas ({sorted(names)})")
        first = answered[0][1]
        check(first["host"] == "trilab.example", "the Host header reaches the replica")
        check(first["forwarded_for"] == "127.0.0.1", "X-Forwarded-For reaches the replica")
        check(bool(first["request_id"]), "nginx gives a request without X-Request-Id one")

        # A submission as a client sends it: its headers and compressed body reach the
        # replica unchanged, and the replica's headers reach the client.
        sent = {
            "Authorization": "Bearer t0ken",
            "Idempotency-Key": "order-7781",
            "Content-Encoding": "gzip",
            "Accept": "application/json",
            "Accept-Encoding": "zstd, br, gzip",
            "X-Request-Id": "pipeline-run-42",
        }
        payload = gzip.compress(b'{"preset": "fig3", "trials": 5}')
        connection = http.client.HTTPConnection(*LISTEN, timeout=10)
        connection.request("POST", "/v1/experiments", body=payload,
                           headers={**sent, "Content-Type": "application/json"})
        response = connection.getresponse()
        posted = json.loads(response.read())
        for header, value in sent.items():
            check(posted["headers"].get(header) == value,
                  f"{header} reaches the replica unchanged ({posted['headers'].get(header)!r})")
        check(posted["body"] == payload.hex(), "a compressed request body reaches the replica unchanged")
        check(response.status == 202, "the replica's status reaches the client")
        for header, value in (("Location", "/v1/jobs/0c5e"), ("Retry-After", "7"),
                              ("X-Request-Id", "pipeline-run-42")):
            check(response.getheader(header) == value,
                  f"the replica's {header} reaches the client ({response.getheader(header)!r})")

        connection = http.client.HTTPConnection(*LISTEN, timeout=10)
        started = time.monotonic()
        # As a browser's EventSource would: gzip accepted (a compressing proxy holds events
        # back until its buffer fills).
        connection.request("GET", "/v1/jobs/0c5e/events", headers={"Accept-Encoding": "gzip"})
        response = connection.getresponse()
        arrivals, received = [], b""
        while len(arrivals) < 2:
            data = response.read1(65536)
            if not data:
                break
            received += data
            arrivals += [time.monotonic() - started] * (received.count(b"data:") - len(arrivals))
        check(
            response.getheader("Content-Type") == "text/event-stream",
            "the event stream keeps its content type",
        )
        check(len(arrivals) == 2, f"both events arrive as sent ({len(arrivals)} found in {received[:60]!r})")
        check(
            len(arrivals) == 2 and arrivals[0] < EVENT_GAP_S / 2 < arrivals[1],
            "events are streamed as sent, not buffered "
            f"(arrived at {', '.join(f'{t:.2f}' for t in arrivals)} s, sent {EVENT_GAP_S} s apart)",
        )
    finally:
        proxy.terminate()
        proxy.wait(timeout=10)
        for server in servers:
            server.shutdown()
    if failures:
        errors.seek(0)
        print("--- nginx error log ---\n" + errors.read(), file=sys.stderr)
        print(f"{len(failures)} check(s) failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]), sys.argv[2]))
