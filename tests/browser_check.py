#!/usr/bin/env python3
"""Loads a page in headless Chromium from a file URL, with the network shut off, over the
DevTools protocol (--remote-debugging-pipe; Python's standard library only), and reports:
every console message, uncaught exception, log entry of level error or warning (a failed
resource load is one), failed request and request that left the machine; the number of
<svg> elements the page has once loaded; and a full-page screenshot as PNG.

    python3 tests/browser_check.py page.html screenshot.png [--expect-svg N] [--check-plots]

With --check-plots it also reads each chart from the laid-out DOM: every point of every
plotted series (polyline.series) must lie inside its chart's plot area (rect.plot), and no
two texts of a chart (title, legend, tick labels) may overlap, by their rendered boxes.

Exit 0 when the page loaded with no error, at least N svg elements and (when asked) every
chart passes; 1 otherwise, with what went wrong printed.
"""
import base64
import json
import os
import select
import shutil
import subprocess
import sys
import tempfile
import time

FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--remote-debugging-pipe",
]


# Runs in the page: what is wrong with its charts, and how many points were checked.
PLOT_CHECK = r"""
(() => {
  const problems = [];
  let points = 0, charts = 0;
  for (const svg of document.querySelectorAll('svg')) {
    const plot = svg.querySelector('rect.plot');
    if (!plot) continue;
    charts++;
    const name = svg.getAttribute('aria-label');
    const b = plot.getBBox();
    for (const line of svg.querySelectorAll('polyline.series')) {
      for (const p of line.points) {
        points++;
        if (p.x < b.x - 0.5 || p.x > b.x + b.width + 0.5 || p.y < b.y - 0.5 || p.y > b.y + b.height + 0.5) {
          problems.push(`${name}: series ${line.dataset.name} point (${p.x}, ${p.y}) outside the plot ${b.x},${b.y} ${b.width}x${b.height}`);
        }
      }
    }
    const texts = [...svg.querySelectorAll('text')].map(t => [t.textContent, t.getBBox()]);
    const w = svg.viewBox.baseVal.width, h = svg.viewBox.baseVal.height;
    for (const [t, r] of texts) {
      if (r.x < -0.5 || r.y < -0.5 || r.x + r.width > w + 0.5 || r.y + r.height > h + 0.5) {
        problems.push(`${name}: text "${t}" outside the chart`);
      }
    }
    for (let i = 0; i < texts.length; i++) {
      for (let j = i + 1; j < texts.length; j++) {
        const [ta, a] = texts[i], [tb, c] = texts[j];
        const dx = Math.min(a.x + a.width, c.x + c.width) - Math.max(a.x, c.x);
        const dy = Math.min(a.y + a.height, c.y + c.height) - Math.max(a.y, c.y);
        if (dx > 1 && dy > 1) problems.push(`${name}: texts "${ta}" and "${tb}" overlap`);
      }
    }
  }
  return {charts, points, problems};
})()
"""


class Browser:
    def __init__(self, binary):
        self.profile = tempfile.mkdtemp(prefix="probecut-chromium-")
        to_child_r, self.to_child = os.pipe()
        self.from_child, from_child_w = os.pipe()
        # The protocol pipe is fd 3 (commands in) and fd 4 (replies out) of the child.
        def setup():
            os.dup2(to_child_r, 3)
            os.dup2(from_child_w, 4)
        self.proc = subprocess.Popen(
            [binary, *FLAGS, f"--user-data-dir={self.profile}", "about:blank"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            preexec_fn=setup,
            pass_fds=(3, 4),
        )
        os.close(to_child_r)
        os.close(from_child_w)
        self.buf = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.to_child, json.dumps(msg).encode() + b"\0")
        return self.next_id

    def read(self, deadline):
        while b"\0" not in self.buf:
            left = deadline - time.time()
            if left <= 0 or not select.select([self.from_child], [], [], left)[0]:
                raise TimeoutError("no reply from Chromium")
            chunk = os.read(self.from_child, 1 << 16)
            if not chunk:
                raise RuntimeError("Chromium closed the protocol pipe")
            self.buf += chunk
        msg, self.buf = self.buf.split(b"\0", 1)
        return json.loads(msg)

    def call(self, method, params=None, session=None, timeout=30):
        i = self.send(method, params, session)
        deadline = time.time() + timeout
        while True:
            m = self.read(deadline)
            if m.get("id") == i:
                if "error" in m:
                    raise RuntimeError(f"{method}: {m['error']}")
                return m.get("result", {})
            self.events.append(m)

    def wait_for(self, method, timeout=30):
        for m in self.events:
            if m.get("method") == method:
                return m
        deadline = time.time() + timeout
        while True:
            m = self.read(deadline)
            self.events.append(m)
            if m.get("method") == method:
                return m

    def close(self):
        try:
            self.send("Browser.close")
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()
        shutil.rmtree(self.profile, ignore_errors=True)


def main():
    page, shot = sys.argv[1], sys.argv[2]
    expect_svg = int(sys.argv[sys.argv.index("--expect-svg") + 1]) if "--expect-svg" in sys.argv else 0
    check_plots = "--check-plots" in sys.argv
    plots = None
    binary = shutil.which("chromium") or shutil.which("chromium-browser")
    if binary is None:
        print("browser_check: no chromium on PATH")
        return 2
    b = Browser(binary)
    problems = []
    try:
        targets = b.call("Target.getTargets")["targetInfos"]
        page_target = next(t for t in targets if t["type"] == "page")
        session = b.call("Target.attachToTarget", {"targetId": page_target["targetId"], "flatten": True})["sessionId"]
        for domain in ("Page", "Runtime", "Log", "Network"):
            b.call(f"{domain}.enable", session=session)
        # No network at all: any request that is not a file would fail loudly.
        b.call("Network.emulateNetworkConditions", {"offline": True, "latency": 0, "downloadThroughput": -1, "uploadThroughput": -1}, session=session)
        url = "file://" + os.path.abspath(page)
        b.call("Page.navigate", {"url": url}, session=session)
        b.wait_for("Page.loadEventFired")
        svg = b.call("Runtime.evaluate", {"expression": "document.querySelectorAll('svg').length", "returnByValue": True}, session=session)["result"]["value"]
        width = b.call("Runtime.evaluate", {"expression": "Math.ceil(document.documentElement.scrollWidth)", "returnByValue": True}, session=session)["result"]["value"]
        height = b.call("Runtime.evaluate", {"expression": "Math.ceil(document.documentElement.scrollHeight)", "returnByValue": True}, session=session)["result"]["value"]
        if check_plots:
            plots = b.call("Runtime.evaluate", {"expression": PLOT_CHECK, "returnByValue": True}, session=session)["result"]["value"]
        b.call("Emulation.setDeviceMetricsOverride", {"width": max(width, 800), "height": max(height, 600), "deviceScaleFactor": 1, "mobile": False}, session=session)
        png = b.call("Page.captureScreenshot", {"format": "png"}, session=session)["data"]
        open(shot, "wb").write(base64.b64decode(png))
        # Let late events (resource failures) arrive.
        deadline = time.time() + 0.5
        try:
            while time.time() < deadline:
                b.events.append(b.read(deadline))
        except TimeoutError:
            pass
    finally:
        b.close()
    for m in b.events:
        method, p = m.get("method"), m.get("params", {})
        if method == "Runtime.consoleAPICalled":
            problems.append(f"console.{p.get('type')}: {[a.get('value') for a in p.get('args', [])]}")
        elif method == "Runtime.exceptionThrown":
            problems.append(f"exception: {p.get('exceptionDetails', {}).get('text')}")
        elif method == "Log.entryAdded" and p["entry"]["level"] in ("error", "warning"):
            problems.append(f"log {p['entry']['level']}: {p['entry'].get('text')} {p['entry'].get('url', '')}")
        elif method == "Network.loadingFailed":
            problems.append(f"request failed: {p.get('errorText')}")
        elif method == "Network.requestWillBeSent" and not p["request"]["url"].startswith("file://"):
            problems.append(f"request left the file: {p['request']['url']}")
    if svg < expect_svg:
        problems.append(f"{svg} svg elements, expected at least {expect_svg}")
    if plots is not None:
        if plots["charts"] < expect_svg:
            problems.append(f"{plots['charts']} charts with a plot area, expected at least {expect_svg}")
        problems.extend(plots["problems"])
        print(f"browser_check: {plots['charts']} charts, {plots['points']} plotted points checked")
    print(f"browser_check: {page}: {svg} svg elements, page {width}x{height}, screenshot {shot}")
    for p in problems:
        print("browser_check: problem:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
