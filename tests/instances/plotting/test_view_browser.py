"""The plan page in a real browser: headless Chromium loads it from a file:// URL with the network cut off.

Checked in the DOM Chromium dumps (``--dump-dom``): one route per machine that works a line, one line mark
per line, one marker per machine; the page's ``?probe=`` moves the slider to three times and records where
the markers are, which must be the timeline's positions (:mod:`instances.plans.timeline`) to 5 cm; the
query string ``?t=`` sets the time on load. A screenshot (``--screenshot``) must have the reference's size
(tests/data/view_reference.png) and non-blank content like it (coarse blocks, not pixel-exact).
``EDVRP_UPDATE_REFERENCE=1`` rewrites the reference. Skipped only when no Chromium binary is found
(``apt-get install chromium``; .ci/run installs it).
"""

from __future__ import annotations

import html as htmlmod
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from instances.generate.generator import generate_instance
from instances.plans.timeline import timeline
from instances.plotting.view import write_view
from instances.solution import Solution

REFERENCE = Path(__file__).resolve().parents[2] / "data" / "view_reference.png"
WINDOW = (1200, 900)


def chromium() -> str | None:
    """The Chromium (or Chrome) binary: ``$EDVRP_CHROMIUM`` or the first one on PATH."""
    env = os.environ.get("EDVRP_CHROMIUM")
    if env:
        return env
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable", "chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


BINARY = chromium()
pytestmark = pytest.mark.skipif(BINARY is None, reason="no chromium binary found (Debian: apt-get install -y "
                                                       "chromium; or set EDVRP_CHROMIUM)")


def run_chromium(args: list[str], profile: Path) -> subprocess.CompletedProcess:
    """Headless Chromium with every network path closed (no DNS, a dead proxy, no background requests)."""
    assert BINARY is not None
    cmd = [BINARY, "--headless", "--disable-gpu", "--no-sandbox", "--no-first-run", "--no-default-browser-check",
           "--disable-extensions", "--disable-background-networking", "--disable-component-update",
           "--disable-sync", "--disable-default-apps", "--hide-scrollbars", "--mute-audio",
           "--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
           f"--user-data-dir={profile}", f"--window-size={WINDOW[0]},{WINDOW[1]}", *args]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=90, check=False)


def _case():
    """A 2-field farm, 3 machines: one per field (boustrophedon), the third stays home."""
    inst = generate_instance(fields=2, machines=3, seed=1)
    routes = [[] for _ in range(3)]
    for ln in inst.farm.lines:
        routes[ln.field].append((ln.id, ln.rank % 2))
    return inst, Solution(routes, method="fieldwise", objective="time")


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    inst, sol = _case()
    out = tmp_path_factory.mktemp("view") / "plan.html"
    write_view(inst, sol, out)
    return inst, sol, out


def _body_attr(dom: str, name: str) -> str:
    m = re.search(r"<body[^>]*\b" + name + r'="([^"]*)"', dom)
    assert m is not None, f"no {name} on <body>"
    return htmlmod.unescape(m.group(1))


def test_the_dom_has_the_routes_lines_and_markers_at_the_timelines_positions(page, tmp_path):
    inst, sol, out = page
    tl = timeline(inst, sol)
    span = tl.makespan
    times = [0.21 * span, 0.5 * span, 0.93 * span]
    start = 0.37 * span
    url = out.as_uri() + f"?t={start:.3f}&probe=" + ",".join(f"{t:.3f}" for t in times)
    done = run_chromium(["--dump-dom", url], tmp_path / "profile")
    assert done.returncode == 0, done.stderr[-2000:]
    dom = done.stdout
    assert _body_attr(dom, "data-ready") == "1"
    used = [k for k, r in enumerate(sol.routes) if r]
    routes = re.findall(r'<g class="route" data-machine="(\d+)"', dom)
    assert sorted(int(k) for k in routes) == used
    assert len(re.findall(r'<line class="line-mark" data-line="\d+"', dom)) == inst.n_lines
    assert len(re.findall(r'<circle class="entrance"', dom)) == 2 * inst.n_lines
    assert len(re.findall(r'<g class="marker"', dom)) == inst.n_machines
    probe = json.loads(_body_attr(dom, "data-probe"))
    assert [p["t"] for p in probe] == pytest.approx([start, *times], abs=1e-3)  # ?t= on load, then the slider
    for p in probe:
        want = np.array(tl.positions(p["t"]))
        assert np.abs(np.array(p["xy"]) - want).max() < 0.05, (p["t"], p["xy"], want.tolist())
    assert probe[1]["status"][2].startswith("at ")  # the third machine stays at the depot
    assert float(_body_attr(dom, "data-render-ms")) > 0


def test_a_screenshot_is_like_the_reference(page, tmp_path):
    from PIL import Image

    inst, sol, out = page
    shot = tmp_path / "shot.png"
    t = 0.5 * timeline(inst, sol).makespan
    done = run_chromium([f"--screenshot={shot}", out.as_uri() + f"?t={t:.3f}"], tmp_path / "profile")
    assert done.returncode == 0 and shot.exists(), done.stderr[-2000:]
    if os.environ.get("EDVRP_UPDATE_REFERENCE"):
        REFERENCE.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(shot, REFERENCE)
    img = np.asarray(Image.open(shot).convert("L"), dtype=float)
    ref = np.asarray(Image.open(REFERENCE).convert("L"), dtype=float)
    assert img.shape == ref.shape == (WINDOW[1], WINDOW[0])
    # not blank: much of it differs from the page's background, in many shades
    values, counts = np.unique(img.astype(int), return_counts=True)
    background = values[counts.argmax()]
    assert (np.abs(img - background) > 30).mean() > 0.05
    assert len(np.unique(img.astype(int))) > 40
    # like the reference in coarse 30 x 30 blocks (fonts and anti-aliasing may differ between machines)
    def blocks(a: np.ndarray) -> np.ndarray:
        h, w = a.shape
        return a[: h // 30 * 30, : w // 30 * 30].reshape(h // 30, 30, w // 30, 30).mean(axis=(1, 3))

    diff = np.abs(blocks(img) - blocks(ref))
    assert diff.mean() < 12 and (diff > 60).mean() < 0.05, (diff.mean(), (diff > 60).mean())
