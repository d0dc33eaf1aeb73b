"""The report tests' browser: a page loaded in a real headless Chromium."""

import shutil
import subprocess

import pytest


def _chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    raise AssertionError("no Chromium on this machine: `make test` installs Debian's chromium")


@pytest.fixture()
def dump_dom(tmp_path):
    """``dump_dom(page)``: the DOM of an HTML file after its scripts ran,
    offline (no network); asserts that the browser exited cleanly and that
    no JavaScript error reached the page's ``js-errors`` box."""
    def load(page):
        profile = tmp_path / "chromium-profile"
        r = subprocess.run(
            [_chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
             "--no-first-run", "--disable-background-networking", "--disable-component-update",
             "--disable-sync", f"--user-data-dir={profile}", "--virtual-time-budget=5000",
             "--dump-dom", page.as_uri()],
            capture_output=True, text=True, timeout=120)
        dom = r.stdout
        assert r.returncode == 0, r.stderr[-2000:]
        assert 'id="js-errors" hidden=""' in dom, dom[dom.find("js-errors") - 50:][:500]
        return dom
    return load
