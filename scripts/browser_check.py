"""Loads report pages in headless Chromium over the DevTools protocol and fails unless each
loads with no console error, no uncaught exception and no request to another origin, shows
every figure it should, and renders; saves a full-page screenshot of each.

    python scripts/browser_check.py --chromium chromium --out DIR URL[=FIGURES] ...

FIGURES is the number of figures the page must show (inline SVGs inside <figure>).
Used by scripts/browser-check.sh, which starts the server and submits the jobs.
"""

import argparse
import base64
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import urllib.parse
import urllib.request

import websocket  # websocket-client

TIMEOUT_S = 60


class Page:
    """One browser tab driven over its DevTools websocket."""

    def __init__(self, ws_url):
        self.ws = websocket.create_connection(ws_url, timeout=TIMEOUT_S)
        self.next_id = 0
        self.events = []

    def call(self, method, **params):
        self.next_id += 1
        ident = self.next_id
        self.ws.settimeout(TIMEOUT_S)
        self.ws.send(json.dumps({"id": ident, "method": method, "params": params}))
        while True:
            message = json.loads(self.ws.recv())
            if message.get("id") == ident:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self.events.append(message)

    def wait_for(self, event, deadline):
        while time.monotonic() < deadline:
            for message in self.events:
                if message.get("method") == event:
                    return message
            self.ws.settimeout(max(0.1, deadline - time.monotonic()))
            self.events.append(json.loads(self.ws.recv()))
        raise TimeoutError(f"no {event} within {TIMEOUT_S} s")

    def drain(self, seconds):
        """Collects the events that arrive within `seconds` (late console messages)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.ws.settimeout(max(0.05, end - time.monotonic()))
            try:
                self.events.append(json.loads(self.ws.recv()))
            except websocket.WebSocketTimeoutException:
                break


def origin(url):
    parts = urllib.parse.urlsplit(url)
    return (parts.scheme, parts.netloc)


def check(browser_port, url, figures, out_dir, index):
    request = urllib.request.Request(
        f"http://127.0.0.1:{browser_port}/json/new?about:blank", method="PUT"
    )
    with urllib.request.urlopen(request, timeout=TIMEOUT_S) as answer:
        target = json.load(answer)
    page = Page(target["webSocketDebuggerUrl"])
    for domain in ("Page", "Runtime", "Log", "Network"):
        page.call(f"{domain}.enable")
    page.call("Emulation.setDeviceMetricsOverride", width=1280, height=900,
              deviceScaleFactor=1, mobile=False)
    page.call("Page.navigate", url=url)
    page.wait_for("Page.loadEventFired", time.monotonic() + TIMEOUT_S)
    page.drain(1.0)
    problems = []
    for message in page.events:
        method, params = message.get("method"), message.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert"):
            problems.append(f"console {params['type']}: {params.get('args')}")
        if method == "Runtime.exceptionThrown":
            problems.append(f"exception: {params.get('exceptionDetails')}")
        if method == "Log.entryAdded" and params["entry"].get("level") == "error":
            problems.append(f"log error: {params['entry'].get('text')}")
        if method == "Network.requestWillBeSent":
            requested = params["request"]["url"]
            if not requested.startswith("data:") and origin(requested) != origin(url):
                problems.append(f"request to another origin: {requested}")
    shown = page.call(
        "Runtime.evaluate",
        expression="document.querySelectorAll('figure > svg').length",
        returnByValue=True,
    )["result"]["value"]
    if figures is not None and shown != figures:
        problems.append(f"{shown} figures shown, expected {figures}")
    tables = page.call(
        "Runtime.evaluate",
        expression="document.querySelectorAll('table').length",
        returnByValue=True,
    )["result"]["value"]
    if tables == 0:
        problems.append("no table")
    shot = page.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)
    path = os.path.join(out_dir, f"report-page-{index}.png")
    with open(path, "wb") as file:
        file.write(base64.b64decode(shot["data"]))
    page.ws.close()
    print(f"{url}: {shown} figures, {tables} tables, {len(page.events)} events, "
          f"screenshot {path}")
    return problems


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--chromium", default="chromium")
    parser.add_argument("--out", required=True)
    parser.add_argument("pages", nargs="+")
    args = parser.parse_args()
    os.makedirs(args.out, exist_ok=True)
    profile = tempfile.mkdtemp()
    browser = subprocess.Popen(
        [args.chromium, "--headless", "--no-sandbox", "--disable-gpu",
         "--no-first-run", "--remote-debugging-port=0", f"--user-data-dir={profile}",
         "about:blank"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    failed = []
    try:
        port_file = os.path.join(profile, "DevToolsActivePort")
        deadline = time.monotonic() + TIMEOUT_S
        while not os.path.exists(port_file) or os.path.getsize(port_file) == 0:
            if time.monotonic() > deadline or browser.poll() is not None:
                sys.exit("chromium did not start its DevTools endpoint")
            time.sleep(0.1)
        with open(port_file) as file:
            port = int(file.readline())
        for index, spec in enumerate(args.pages):
            url, _, count = spec.partition("=")
            problems = check(port, url, int(count) if count else None, args.out, index)
            failed.extend(f"{url}: {p}" for p in problems)
    finally:
        browser.terminate()
        try:
            browser.wait(timeout=10)
        except subprocess.TimeoutExpired:
            browser.kill()
        shutil.rmtree(profile, ignore_errors=True)
    if failed:
        print("\n".join(failed))
        sys.exit(1)
    print(f"{len(args.pages)} report pages load cleanly")


if __name__ == "__main__":
    main()
