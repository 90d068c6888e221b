"""The 3D view in a real browser: Debian's Chromium, headless, software WebGL (SwiftShader),
driven by Playwright for Python (no downloaded browser).

Each test loads a page from disk, waits for its first frame (the viewer marks
``<html data-frame="drawn">`` once a pixel of it could be read back) and checks screenshots:
the terrain is drawn in the ramp's colours and lit, a drag and the exaggeration slider change
the view, the drape shows, text from the input runs nothing, and no console error and no
network request happened. ``make test`` installs Chromium when it is missing; without it these
tests skip, or fail when the environment variable ``CI`` is set.

``ANISOTERRAIN_SCREENSHOTS=DIR`` keeps the screenshots there (the README's come from
``ANISOTERRAIN_SCREENSHOTS=docs/images``). Run as a script,
``python tests/test_view_browser.py 1025 4097 8193`` prints page sizes and first-frame times.
"""

from __future__ import annotations

import io
import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import anisoterrain as at
from anisoterrain.viz.view import write_view

CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-unsafe-swiftshader",
    "--use-angle=swiftshader",
]
VIEWPORT = {"width": 1280, "height": 880}
#: The page's clear colour (#1b1e23).
BACKGROUND = np.array([0x1B, 0x1E, 0x23])


def chromium_path():
    return os.environ.get("ANISOTERRAIN_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def _missing(reason):
    if os.environ.get("CI"):
        pytest.fail(f"{reason}; CI must run the browser tests (make browser installs Chromium)")
    pytest.skip(f"{reason} (make browser installs it)")


@pytest.fixture(scope="module")
def browser():
    exe = chromium_path()
    if exe is None:
        _missing("no chromium on PATH")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("playwright is not installed (pip install .[test])")
    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=exe, args=CHROMIUM_ARGS)
        yield chromium
        chromium.close()


class Loaded:
    """A page loaded from disk, with what it logged and requested."""

    def __init__(self, browser, path, viewport=VIEWPORT):
        self.path = Path(path)
        self.page = browser.new_page(viewport=viewport)
        self.console, self.errors, self.requests = [], [], []
        self.page.on("console", lambda m: self.console.append((m.type, m.text)))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        started = time.perf_counter()
        self.page.goto(self.path.resolve().as_uri())
        # A selector wait, not wait_for_function: the page's CSP forbids the eval that polling needs.
        self.page.wait_for_selector("html[data-frame=drawn]", state="attached", timeout=120_000)
        self.wall_seconds = time.perf_counter() - started
        self.first_frame_ms = self.page.evaluate("window.anisoterrainViewer.firstFrameMs")

    def frames(self):
        return self.page.evaluate("window.anisoterrainViewer.frames")

    def wait_for_frame(self, after):
        deadline = time.monotonic() + 60
        while self.frames() <= after:
            if time.monotonic() > deadline:
                raise TimeoutError("no new frame within 60 s")
            self.page.wait_for_timeout(50)

    def screenshot(self, name=None):
        png = self.page.screenshot()
        keep = os.environ.get("ANISOTERRAIN_SCREENSHOTS")
        if keep and name:
            Path(keep).mkdir(parents=True, exist_ok=True)
            (Path(keep) / name).write_bytes(png)
        from PIL import Image

        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(np.int16)

    def check_clean(self):
        """No console error, no uncaught exception, no request but the page itself."""
        assert self.errors == []
        assert [text for kind, text in self.console if kind == "error"] == []
        assert self.requests == [self.path.resolve().as_uri()]

    def close(self):
        self.page.close()


def view_region(page):
    """The part of the screenshot that shows the 3D view (right of the legend column)."""
    left, right, bottom = page.page.evaluate(
        "(() => { const v = document.querySelector('.view').getBoundingClientRect();"
        " return [Math.ceil(v.left), Math.floor(v.right), Math.floor(v.bottom)]; })()"
    )
    return np.s_[0:bottom, left:right]


def terrain_mask(image):
    """Pixels that are not the clear colour."""
    return np.abs(image - BACKGROUND).max(axis=2) > 12


def _linear(srgb):
    c = np.asarray(srgb, dtype=np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def ramp_match(pixels, colours, min_cos=0.995):
    """For each pixel, the index of the ramp colour it is a lit version of, or -1.

    A Lambert surface under white light has the linear colour ``k * albedo`` (``k`` the light
    falling on it), so its direction in linear RGB is the albedo's; ``min_cos`` bounds the
    angle between them (8-bit rounding of the darker pixels).
    """
    p = _linear(pixels)
    c = _linear(colours)
    p_norm = p / np.maximum(np.linalg.norm(p, axis=1, keepdims=True), 1e-12)
    c_norm = c / np.maximum(np.linalg.norm(c, axis=1, keepdims=True), 1e-12)
    cos = p_norm @ c_norm.T
    best = cos.argmax(axis=1)
    brightness = np.linalg.norm(p, axis=1) / np.maximum(np.linalg.norm(c[best], axis=1), 1e-12)
    return np.where(cos[np.arange(len(p)), best] >= min_cos, best, -1), brightness


def ramp(name):
    import matplotlib

    return np.rint(matplotlib.colormaps[name](np.linspace(0, 1, 256))[:, :3] * 255)


@pytest.fixture(scope="module")
def reference_dem():
    """The reference terrain of the docs: an anisotropic CFBS, ridges turned by 30 degrees."""
    return at.generate(at.CFBS(0.5, 0.9, rho=0.5, azimuth=30.0), 513, seed=1, relief=150.0)


@pytest.fixture(scope="module")
def reference_page(tmp_path_factory, reference_dem):
    path = tmp_path_factory.mktemp("view") / "reference.html"
    write_view(reference_dem, path, exaggeration=1.5, analysis=True, source="reference.tif")
    return path


def test_terrain_is_drawn_lit_and_in_the_ramp_colours(browser, reference_page):
    page = Loaded(browser, reference_page)
    try:
        image = page.screenshot("view.png")
        page.check_clean()
        region = image[view_region(page)]
        drawn = terrain_mask(region)
        assert drawn.mean() > 0.15  # the terrain fills a good part of the view, not a blank canvas
        index, brightness = ramp_match(region[drawn & (region.max(axis=2) > 40)], ramp("terrain"))
        matched = index >= 0
        assert matched.mean() > 0.8  # nearly every pixel is a shade of a ramp colour
        # Heights of the whole range: low, middle and high colours each on at least 3% of the pixels.
        assert (index[matched] < 85).mean() > 0.03 and (index[matched] >= 170).mean() > 0.03
        assert ((index[matched] >= 85) & (index[matched] < 170)).mean() > 0.03
        # Lit: pixels of one ramp colour come in different brightnesses (slopes facing the light or not).
        mid = (index >= 100) & (index < 140)
        assert brightness[mid].std() / brightness[mid].mean() > 0.1
        # The title, the legend in meters and the polar plot are there, as text.
        assert page.page.text_content(".title").startswith("CFBS terrain (hx 0.5, hy 0.9")
        labels = page.page.locator(".legend-label").all_text_contents()
        assert labels and all(text.endswith(" m") for text in labels)
        assert page.page.locator(".polar canvas").count() == 1
    finally:
        page.close()


def changed(a, b):
    return (np.abs(a - b).max(axis=2) > 24).mean()


def test_drag_slider_and_wheel_change_the_view(browser, reference_page):
    page = Loaded(browser, reference_page)
    try:
        region = view_region(page)
        before = page.screenshot()[region]
        frames = page.frames()
        page.page.mouse.move(760, 420)
        page.page.mouse.down()
        page.page.mouse.move(600, 380, steps=8)
        page.page.mouse.up()
        page.wait_for_frame(frames)
        dragged = page.screenshot()[region]
        assert changed(before, dragged) > 0.1
        # The slider, as a keyboard user moves it: End sets its maximum, 10x.
        drawn_before = terrain_mask(dragged).mean()
        frames = page.frames()
        page.page.focus("#exaggeration")
        page.page.keyboard.press("End")
        page.wait_for_frame(frames)
        assert page.page.evaluate("window.anisoterrainViewer.exaggeration") == 10
        assert page.page.text_content(".controls .value") == "10.0\u00d7"
        steep = page.screenshot()[region]
        assert changed(dragged, steep) > 0.1
        assert terrain_mask(steep).mean() > drawn_before  # taller terrain covers more of the view
        # The wheel zooms in: the terrain covers more of the view again.
        frames = page.frames()
        page.page.mouse.move(800, 440)
        page.page.mouse.wheel(0, -500)
        page.wait_for_frame(frames)
        page.page.wait_for_timeout(300)  # the wheel's events may come in several frames
        zoomed = page.screenshot()[region]
        assert terrain_mask(zoomed).mean() > terrain_mask(steep).mean() + 0.05
        page.check_clean()
    finally:
        page.close()


def test_compass_points_north_and_turns_with_the_camera(browser, reference_page):
    """The home view looks from azimuth -70 degrees (south-south-east), 35 degrees up, so its
    horizontal view direction has bearing -20: north lies 20 degrees clockwise of it on the
    ground, and the tilt foreshortens the along-view part by sin(35): on the screen north is
    atan(tan 20 / sin 35) clockwise from up. An orbit drag turns it."""
    import math

    page = Loaded(browser, reference_page)
    try:
        expected = math.degrees(math.atan(math.tan(math.radians(20.0)) / math.sin(math.radians(35.0))))
        home = page.page.evaluate("window.anisoterrainViewer.northDeg")
        assert home == pytest.approx(expected, abs=2.0)  # perspective: the target is at the centre
        transform = page.page.get_attribute(".compass g", "transform")
        assert transform == f"rotate({home:.2f})"
        box = page.page.locator(".compass").bounding_box()
        view = page.page.locator(".view").bounding_box()
        assert box["x"] + box["width"] <= view["x"] + view["width"] and box["y"] - view["y"] < 20  # upper right
        frames = page.frames()
        page.page.mouse.move(760, 420)
        page.page.mouse.down()
        page.page.mouse.move(560, 420, steps=8)  # a horizontal drag orbits about the vertical axis
        page.page.mouse.up()
        page.wait_for_frame(frames)
        turned = page.page.evaluate("window.anisoterrainViewer.northDeg")
        assert abs((turned - home + 180.0) % 360.0 - 180.0) > 20.0
        page.check_clean()
    finally:
        page.close()


def test_drape_shows_and_switches_off(browser, reference_dem, tmp_path):
    # A drape of two colours the terrain ramp does not have: red and blue blocks of 64 x 64 points.
    rows, cols = reference_dem.shape
    blocks = ((np.arange(rows)[:, None] // 64 + np.arange(cols)[None, :] // 64) % 2).astype(bool)
    rgb = np.where(blocks[..., None], np.array([230, 30, 30], np.uint8), np.array([30, 30, 230], np.uint8))
    path = tmp_path / "drape.html"
    write_view(reference_dem, path, drape=rgb)
    page = Loaded(browser, path)
    try:
        region = view_region(page)
        image = page.screenshot()[region]
        pixels = image[terrain_mask(image) & (image.max(axis=2) > 40)]
        index, _ = ramp_match(pixels, np.array([[230, 30, 30], [30, 30, 230]]), min_cos=0.99)
        assert (index == 0).mean() > 0.2 and (index == 1).mean() > 0.2
        frames = page.frames()
        page.page.click("#drape")
        page.wait_for_frame(frames)
        image = page.screenshot()[region]
        pixels = image[terrain_mask(image) & (image.max(axis=2) > 40)]
        index, _ = ramp_match(pixels, np.array([[230, 30, 30], [30, 30, 230]]), min_cos=0.99)
        assert (index >= 0).mean() < 0.05  # height colours again
        page.check_clean()
    finally:
        page.close()
    # The radar mask of the reference terrain, for the docs.
    path = tmp_path / "mask.html"
    write_view(reference_dem, path, drape="mask", exaggeration=1.5)
    page = Loaded(browser, path)
    try:
        image = page.screenshot("view_mask.png")[view_region(page)]
        classes = np.array([[200, 200, 200], [255, 64, 51], [51, 115, 255]])
        index, _ = ramp_match(image[terrain_mask(image) & (image.max(axis=2) > 40)], classes, min_cos=0.99)
        assert (index == 0).mean() > 0.05 and (index == 1).mean() > 0.05 and (index == 2).mean() > 0.001
        page.check_clean()
    finally:
        page.close()


def test_rivers_drape_shows_the_network_by_order(browser, tmp_path):
    """The rivers and lakes of a real landscape (the Jacksboro DEM in UTM) over its land colours: the
    page loads clean, the rivers show in their order colours and the legend lists the orders."""
    from real_dems import jacksboro_tif

    from anisoterrain.io import read_dem, reproject
    from anisoterrain.viz.palette import order_colours

    dem = reproject(read_dem(jacksboro_tif(tmp_path)), "utm", resolution=90.0)
    path = tmp_path / "rivers.html"
    write_view(dem, path, drape="rivers", river_threshold=2e6, exaggeration=3.0, source="jacksboro_utm.tif")
    page = Loaded(browser, path)
    try:
        image = page.screenshot("view_rivers.png")[view_region(page)]
        page.check_clean()
        labels = [text.strip() for text in page.page.locator(".legend-class").all_text_contents()]
        orders = [label for label in labels if label.startswith("river, Strahler order")]
        assert labels[0] == "lake (filled depression)" and orders[0] == "river, Strahler order 1" and len(orders) >= 3
        pixels = image[terrain_mask(image) & (image.max(axis=2) > 40)]
        index, _ = ramp_match(pixels, np.rint(order_colours(len(orders)) * 255), min_cos=0.995)
        assert (index >= 0).mean() > 0.01  # the rivers, lit, in their order colours
        land, _ = ramp_match(pixels, ramp("terrain")[64:])
        assert (land >= 0).mean() > 0.5  # the rest is the land colours of the heights
        assert "rivers (drainage area >= 2e+06 m\u00b2)" in page.page.text_content(".panel")
    finally:
        page.close()


def test_text_from_the_input_runs_nothing(browser, tmp_path):
    evil = '</script><script>window.pwned = 1</script><img src=x onerror="window.pwned = 2">'
    dem = at.generate(at.FBS(0.7), 65, seed=1)
    dem.attrs["description"] = evil
    path = tmp_path / "evil.html"
    write_view(dem, path, title=evil, source="x</script><script>window.pwned=3</script>.tif")
    page = Loaded(browser, path)
    try:
        assert page.page.evaluate("typeof window.pwned") == "undefined"
        assert page.page.text_content(".title") == evil
        assert f"description: {evil}" in page.page.text_content(".panel")
        assert page.page.title() == evil
        assert page.page.locator("img").count() == 0 and page.page.locator("script").count() == 2
        page.check_clean()
    finally:
        page.close()


def measure(browser, n, tmp_path):
    """(page bytes, first-frame seconds from navigation, wall seconds) of the FBS(0.7) n x n view."""
    dem = at.generate(at.FBS(0.7), n, seed=1)
    path = write_view(dem, Path(tmp_path) / f"fbs{n}.html", force=True)
    del dem
    page = Loaded(browser, path)
    try:
        page.check_clean()
        return path.stat().st_size, page.first_frame_ms / 1000, page.wall_seconds
    finally:
        page.close()


def test_8193_page_under_30_mb_first_frame_within_10_s(browser, tmp_path):
    size, first_frame, _ = measure(browser, 8193, tmp_path)
    assert size < 30e6
    assert first_frame < 10.0


if __name__ == "__main__":  # page sizes and first-frame times: python tests/test_view_browser.py 1025 4097 8193
    import tempfile

    from playwright.sync_api import sync_playwright

    with sync_playwright() as p, tempfile.TemporaryDirectory() as tmp:
        chromium = p.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        for n in map(int, sys.argv[1:]):
            runs = [measure(chromium, n, tmp) for _ in range(3)]
            frames = sorted(r[1] for r in runs)
            print(
                f"{n}^2: page {runs[0][0] / 1e6:.1f} MB, first frame {frames[1]:.2f} s "
                f"(median of 3; {frames[0]:.2f}-{frames[2]:.2f} s)",
                flush=True,
            )
        chromium.close()
