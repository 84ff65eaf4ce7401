"""The animation page in a real headless Chromium, offline, from a file:// URL.

Each scenario page is loaded once with the network cut; the tests then check that it
reports no error, requests nothing but itself, advances when played, obeys its controls,
and draws the arm and the dough (or the paddle and the ball). The screenshot is kept in
``test-artifacts/animation_<scenario>.png``.

Run only these: ``python -m pytest tests/viz/browser -m browser``.
"""

from __future__ import annotations

import colorsys
import io
import math
import os
from pathlib import Path
from urllib.parse import urlparse

import numpy as np
import pytest

from tosscatch.viz.animation import write_animation
from tosscatch.viz.scene import COLOR_BALL, COLOR_DOUGH, COLOR_LINK, COLOR_PADDLE

pytestmark = pytest.mark.browser

ROOT = "/meshcat/tosscatch/"
DATA = "JSON.parse(document.getElementById('tc-data').textContent)"
NEXT_FRAMES = "new Promise(r => requestAnimationFrame(() => requestAnimationFrame(() => r(true))))"


@pytest.fixture(scope="module", params=["pizza", "paddle"])
def page(request, chromium, synthetic_runs):
    """(scenario, chromium) with the scenario's page loaded and ready."""
    scenario = request.param
    html = write_animation(synthetic_runs[scenario])
    chromium.navigate(html.resolve().as_uri())
    chromium.wait_for("window.tosscatchPlayer && window.tosscatchPlayer.ready", timeout=60)
    return scenario, chromium


def test_loads_offline_without_errors(page):
    _, browser = page
    browser.evaluate(NEXT_FRAMES)
    assert browser.errors() == []
    assert browser.evaluate("document.title")
    assert browser.evaluate("!!document.querySelector('#meshcat-pane canvas')")
    assert browser.evaluate("!!viewer.renderer.getContext()"), "no WebGL context"
    # The only request is the page itself; data: URLs are inline content, not network.
    requests = browser.requests()
    assert requests[0] == browser.url
    for url in requests[1:]:
        assert urlparse(url).scheme == "data", f"unexpected request {url}"
    # The harness really is offline: a fetch of a web address fails.
    failed = browser.evaluate("fetch('https://example.com/x.js').then(() => false, () => true)")
    assert failed is True
    browser.events.clear()  # the failed fetch logs a network error on purpose


def test_advances_when_played(page):
    scenario, browser = page
    moving = ROOT + ("dough" if scenario != "paddle" else "ball")
    start = browser.evaluate("tosscatchPlayer.pause(); tosscatchPlayer.seek(tosscatchPlayer.start)")
    before = browser.evaluate(f"tosscatchPlayer.nodeState('{moving}').position")
    browser.evaluate("document.getElementById('tc-play').click(); true")
    assert browser.evaluate("tosscatchPlayer.playing") is True
    target = start + 0.2 * browser.evaluate("tosscatchPlayer.duration")
    browser.wait_for(f"tosscatchPlayer.time > {target}", timeout=60)
    browser.evaluate("document.getElementById('tc-play').click(); true")
    assert browser.evaluate("tosscatchPlayer.playing") is False
    after = browser.evaluate(f"tosscatchPlayer.nodeState('{moving}').position")
    assert np.linalg.norm(np.subtract(after, before)) > 1e-3  # [m] the object moved
    label = browser.evaluate("document.getElementById('tc-time').textContent")
    assert label.startswith("t = ") and label.endswith(" s")
    assert browser.errors() == []


def test_controls(page):
    _, browser = page
    start, end = browser.evaluate("[tosscatchPlayer.start, tosscatchPlayer.end]")
    browser.evaluate("tosscatchPlayer.pause(); true")
    # The time slider seeks.
    mid = start + 0.37 * (end - start)
    browser.evaluate(
        f"var s = document.getElementById('tc-slider'); s.value = '{mid}';"
        "s.dispatchEvent(new Event('input')); true"
    )
    assert math.isclose(browser.evaluate("tosscatchPlayer.time"), mid, abs_tol=1e-9)
    # The speed selector scales the advance per wall-clock second: step() is the loop's body.
    browser.evaluate(
        "var v = document.getElementById('tc-speed'); v.value = '0.5';"
        "v.dispatchEvent(new Event('change')); true"
    )
    assert browser.evaluate("tosscatchPlayer.speed") == 0.5
    browser.evaluate(f"tosscatchPlayer.seek({start}); tosscatchPlayer.step(0.1)")
    assert math.isclose(browser.evaluate("tosscatchPlayer.time"), start + 0.05, abs_tol=1e-9)
    # Looping wraps around; without the loop the player stops at the end.
    duration = end - start
    browser.evaluate(
        f"tosscatchPlayer.seek({end - 0.01 * duration}); tosscatchPlayer.step({0.04 * duration})"
    )
    assert math.isclose(
        browser.evaluate("tosscatchPlayer.time"), start + 0.01 * duration, rel_tol=1e-6
    )
    browser.evaluate(
        "document.getElementById('tc-loop').click(); tosscatchPlayer.play();"
        f"tosscatchPlayer.seek({end - 0.01 * duration});"
        f"tosscatchPlayer.step({0.04 * duration}); true"
    )
    assert browser.evaluate(
        "[tosscatchPlayer.time, tosscatchPlayer.playing, tosscatchPlayer.loop]"
    ) == [
        end,
        False,
        False,
    ]
    browser.evaluate("document.getElementById('tc-loop').click(); true")
    assert browser.evaluate("tosscatchPlayer.loop") is True
    assert browser.errors() == []


def _hue_sat(rgb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hsv = np.array([colorsys.rgb_to_hsv(*(c / 255.0)) for c in rgb.reshape(-1, 3)])
    return hsv[:, 0] * 360.0, hsv[:, 1]


def _looks_like(img: np.ndarray, xy: dict, color: int, half: int = 3) -> float:
    """Fraction of the (2*half+1)^2 pixels around xy whose hue matches ``color``."""
    x, y = round(xy["x"]), round(xy["y"])
    patch = img[max(y - half, 0) : y + half + 1, max(x - half, 0) : x + half + 1, :3].astype(float)
    want = np.array([(color >> 16) & 255, (color >> 8) & 255, color & 255], dtype=float)
    hue, sat = _hue_sat(patch)
    want_hue, _ = _hue_sat(want)
    dh = np.abs((hue - want_hue[0] + 180.0) % 360.0 - 180.0)
    return float(np.mean((dh < 20.0) & (sat > 0.15)))


def test_screenshot_shows_the_scene(page, artifacts):
    from PIL import Image

    scenario, browser = page
    browser.evaluate(f"tosscatchPlayer.setSpeed({DATA}.speed)")
    # A frame in mid-flight (pizza) or mid-run (paddle), paused, rendered twice.
    if scenario == "paddle":
        browser.evaluate(
            "tosscatchPlayer.pause();"
            "tosscatchPlayer.seek(tosscatchPlayer.start + 0.5 * tosscatchPlayer.duration)"
        )
    else:
        browser.evaluate(
            f"tosscatchPlayer.pause(); var d = {DATA};"
            "var f = d.phase.map((p, i) => p === 1 ? i : -1).filter(i => i >= 0);"
            "tosscatchPlayer.seek(d.times[f[Math.floor(f.length / 2)]])"
        )
    browser.evaluate(NEXT_FRAMES)
    png = browser.screenshot()
    (artifacts / f"animation_{scenario}.png").write_bytes(png)
    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    assert img.shape[0] >= 600 and img.shape[1] >= 1000

    # Not blank: the 3D pane varies and holds many colours (shading, not a flat fill).
    pane = img[220:740, 400:1200]
    assert pane.std() > 10.0
    assert len(np.unique(pane.reshape(-1, 3), axis=0)) > 200

    # The objects are where the page says they are, in their own colours.
    checks: list[tuple[str, list | None, int]] = []
    links = [n for n in browser.evaluate(f"{DATA}.nodes") if "/arm/link_" in n]
    for link in links:
        if browser.evaluate(f"tosscatchPlayer.nodeState('{link}').visible"):
            checks.append((link, None, COLOR_LINK))
    if scenario == "paddle":
        checks += [
            (ROOT + "ball", None, COLOR_BALL),
            (ROOT + "paddle", [0.0, 0.2, 0.0], COLOR_PADDLE),
        ]
    else:
        checks.append((ROOT + "dough", [-0.5, 0.0, 0.5], COLOR_DOUGH))  # top face, off the mark
    found = {}
    for path, local, color in checks:
        xy = browser.evaluate(f"tosscatchPlayer.project('{path}', {local or 'null'})")
        assert xy["inside"], f"{path} is outside the view"
        found[path] = _looks_like(img, xy, color)
    drawn_links = [found[p] > 0.3 for p, _, c in checks if c == COLOR_LINK]
    assert sum(drawn_links) >= max(1, len(drawn_links) - 1), found
    for path, _, color in checks:
        if color != COLOR_LINK:
            assert found[path] > 0.3, (path, found)
    assert browser.errors() == []


@pytest.mark.skipif(
    "TOSSCATCH_ANIMATION_RUN" not in os.environ,
    reason="set TOSSCATCH_ANIMATION_RUN=<run folder> to screenshot a real run",
)
def test_screenshot_of_a_real_run(chromium, artifacts):
    """A frame of a scenario's own run, e.g. for the README; checks it loads without errors.

    ``TOSSCATCH_ANIMATION_RUN=runs/pizza python -m pytest tests/viz/browser -k real_run``
    rebuilds ``animation.html`` there and writes ``test-artifacts/animation_run_<scenario>.png``
    at the fraction ``TOSSCATCH_ANIMATION_AT`` (default 0.5) of the run.
    """
    run = Path(os.environ["TOSSCATCH_ANIMATION_RUN"])
    at = float(os.environ.get("TOSSCATCH_ANIMATION_AT", "0.5"))
    html = write_animation(run)
    chromium.navigate(html.resolve().as_uri())
    chromium.wait_for("window.tosscatchPlayer && window.tosscatchPlayer.ready", timeout=60)
    scenario = chromium.evaluate(f"{DATA}.scenario")
    chromium.evaluate(
        f"tosscatchPlayer.pause(); tosscatchPlayer.seek(tosscatchPlayer.start + {at}"
        " * tosscatchPlayer.duration)"
    )
    chromium.evaluate(NEXT_FRAMES)
    (artifacts / f"animation_run_{scenario}.png").write_bytes(chromium.screenshot())
    assert chromium.errors() == []
