"""Headless Chromium (Debian's) driven by Playwright, for the playback tests."""

import os
import shutil

import pytest

CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--no-first-run",
]
MESH_COUNT_JS = "() => { let n = 0; viewer.scene.traverse(o => { if (o.isMesh) n++; }); return n; }"


def require_chromium():
    """Skip where Chromium is not installed, except in CI, where that is a failure."""
    if os.path.exists(CHROMIUM):
        return
    if os.environ.get("CI"):
        pytest.fail(f"Chromium not found at {CHROMIUM}; .ci/run installs it with apt-get")
    pytest.skip("Chromium is not installed (apt-get install chromium)")


def open_page(playwright, path, requests=None):
    """Open ``path`` in headless Chromium; every URL the page asks for goes into ``requests``."""
    browser = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
    page = browser.new_page(viewport={"width": 800, "height": 600})
    if requests is not None:
        page.on("request", lambda request: requests.append(request.url))
    page.goto(path.resolve().as_uri())
    page.wait_for_function("window.armrlReady === true", timeout=60_000)
    return browser, page
