"""Screenshots of the MLflow UI for docs/mlflow-ui.md: headless Chromium driven over the DevTools
protocol (it closes MLflow's assistant panel), each view captured as a user opens it.

    python docs/img/mlflow_screenshots.py http://127.0.0.1:5000 <experiment id> <parent run id> \
        <child run id>... [--store sqlite:///$PWD/mlflow.db]

with ``mlflow server`` (or ``mlflow ui``) running on the sweep's store. With ``--store`` it also
makes the sweep's report with the real command and captures the top of ``report.html``; with
``--replay <run id>`` (a Drake run: MuJoCo records no replay) it replays that run and captures
its artifacts.
"""

from __future__ import annotations

import argparse
import base64
import itertools
import json
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from websockets.sync.client import connect

CHROMIUM = "/usr/bin/chromium"
HERE = Path(__file__).parent
CLOSE_ASSISTANT = (
    "document.querySelector('[data-component-id=\"mlflow.assistant.chat_panel.close\"]')?.click()"
)


#: Type into the chart view's search box, as a person would (React reads the input event).
SEARCH_CHARTS = """
const box = document.querySelector('input[placeholder="Search metric charts"]');
Object.getOwnPropertyDescriptor(HTMLInputElement.prototype, 'value').set.call(box, %s);
box.dispatchEvent(new Event('input', {bubbles: true}));
"""


class Page:
    """One Chromium tab over the DevTools protocol."""

    def __init__(self, port: int, width: int, height: int) -> None:
        self.profile = tempfile.mkdtemp()
        self.browser = subprocess.Popen(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run"]
            + ["--disable-background-networking", "--disable-component-update"]
            + [f"--user-data-dir={self.profile}", f"--remote-debugging-port={port}"]
            + [f"--window-size={width},{height}", "about:blank"],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(50):
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{port}/json") as response:
                    targets = json.load(response)
                break
            except OSError:
                time.sleep(0.2)
        page = next(t for t in targets if t["type"] == "page")
        self.socket = connect(page["webSocketDebuggerUrl"], max_size=None).__enter__()
        self.ids = itertools.count(1)
        self.call(
            "Emulation.setDeviceMetricsOverride",
            width=width,
            height=height,
            deviceScaleFactor=1,
            mobile=False,
        )

    def call(self, method: str, **params):
        number = next(self.ids)
        self.socket.send(json.dumps({"id": number, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.recv())
            if message.get("id") == number:
                return message.get("result", {})

    def run(self, script: str):
        result = self.call("Runtime.evaluate", expression=script, returnByValue=True)
        return result.get("result", {}).get("value")

    def open(self, url: str, wait: float = 20.0) -> None:
        """Load ``url`` afresh (a reload, so that the UI reads its saved state again)."""
        self.call("Page.navigate", url="about:blank")
        self.call("Page.navigate", url=url)
        time.sleep(wait)
        self.run(CLOSE_ASSISTANT)
        time.sleep(1.5)

    def shoot(self, name: str) -> Path:
        data = self.call("Page.captureScreenshot", format="png")["data"]
        path = HERE / name
        path.write_bytes(base64.b64decode(data))
        return path

    def close(self) -> None:
        self.socket.close()
        self.browser.terminate()
        self.browser.wait(timeout=30)


def main(
    base: str,
    experiment: str,
    parent: str,
    children: list[str],
    store: str | None,
    replayed: str | None,
) -> None:
    """The views a user meets, in the order ``docs/mlflow-ui.md`` shows them: the address the
    sweep printed (its saved view), the same view as charts, the parent run, the compare view."""
    page = Page(9333, 1500, 950)
    view = f"{base}/#/experiments/{experiment}/runs?viewStateShareKey={parent}"
    try:
        page.open(view)
        print(page.shoot("mlflow-runs-grouped.png"))
        page.open(f"{view}&compareRunsMode=CHART")
        page.run(SEARCH_CHARTS % json.dumps("true/"))
        time.sleep(3)
        print(page.shoot("mlflow-charts-grouped.png"))
        page.open(f"{base}/#/experiments/{experiment}/runs/{parent}")
        print(page.shoot("mlflow-parent.png"))
        ids = json.dumps(children)
        page.open(f'{base}/#/compare-runs?runs={ids}&experiments=["{experiment}"]', wait=25)
        print(page.shoot("mlflow-compare.png"))
        gaitbench = [sys.executable, "-m", "gaitbench"]
        if store:
            report = Path(tempfile.mkdtemp()) / "report"
            subprocess.run(
                [*gaitbench, "report", parent, "--tracking-uri", store, "--out", str(report)],
                check=True,
            )
            page.open((report / "report.html").as_uri(), wait=5)
            print(page.shoot("report-top.png"))
        if store and replayed:
            out = Path(tempfile.mkdtemp())
            subprocess.run(
                [*gaitbench, "replay", replayed, "--tracking-uri", store, "--out", str(out)],
                check=True,
            )
            run = f"{base}/#/experiments/{experiment}/runs/{replayed}"
            page.open(f"{run}/artifacts/replay/filmstrip.png")
            print(page.shoot("mlflow-replay-artifacts.png"))
    finally:
        page.close()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("base")
    parser.add_argument("experiment")
    parser.add_argument("parent")
    parser.add_argument("children", nargs="+")
    parser.add_argument("--store", help="the sweep's tracking URI: also its report")
    parser.add_argument("--replay", help="with --store: a Drake run of the experiment to replay")
    args = parser.parse_args()
    main(args.base, args.experiment, args.parent, args.children, args.store, args.replay)
