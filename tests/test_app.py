"""The browser view, in a real headless Chromium: agents are drawn, Step and switch change it."""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
OUTPUT = ROOT / "test-output"
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
FLAGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]

pytestmark = pytest.mark.skipif(
    not os.path.exists(CHROMIUM),
    reason="Debian's chromium is not installed (scripts/test installs it when run as root)",
)


def role_pixels(path: Path, role: str) -> int:
    """How many pixels of a picture have the colour of a role."""
    from PIL import Image

    from model.io.draw import ROLE_COLOURS

    code = ROLE_COLOURS[role].lstrip("#")
    want = tuple(int(code[i : i + 2], 16) for i in (0, 2, 4))
    with Image.open(path) as image:
        rgb = image.convert("RGB")
        pixels = [rgb.getpixel((x, y)) for x in range(rgb.width) for y in range(rgb.height)]
    return sum(1 for p in pixels if all(abs(a - b) < 12 for a, b in zip(p, want, strict=True)))


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    port = free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "solara",
            "run",
            "model.io.app",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--no-open",
            "--production",
        ],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}/"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            urllib.request.urlopen(url, timeout=2)
            break
        except OSError:
            time.sleep(0.5)
    else:
        proc.kill()
        pytest.fail("the app did not start within 120 s")
    yield url
    proc.terminate()
    proc.wait(timeout=30)


def test_the_page_draws_the_formation_and_reacts_to_step_and_switch(server):
    from playwright.sync_api import sync_playwright

    OUTPUT.mkdir(exist_ok=True)
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(server)
        page.get_by_text("leader's formation:").wait_for(timeout=90_000)
        page.wait_for_function("document.images.length >= 2", timeout=60_000)
        picture = page.evaluate("document.images[0].src")
        assert "Loading" not in page.inner_text("body")
        page.screenshot(path=str(OUTPUT / "app.png"), full_page=True)
        for _ in range(3):
            page.get_by_role("button", name="Step").click()
        page.get_by_text("Time: 3.0").wait_for(timeout=30_000)
        page.wait_for_function(
            "before => document.images[0].src !== before", arg=picture, timeout=30_000
        )
        page.get_by_role("button", name="add agent").click()
        page.get_by_role("button", name="line", exact=True).click()
        page.get_by_text("ordered: line").wait_for(timeout=30_000)
        for _ in range(25):
            page.get_by_role("button", name="Step").click()
        page.get_by_text("leader's formation: line").wait_for(timeout=60_000)
        shot = OUTPUT / "formation.png"
        page.locator("img").first.screenshot(path=str(shot))
        # right-follower blue is used for nothing but agents in the picture
        assert role_pixels(shot, "right_follower") > 20, "the followers are drawn"
        page.screenshot(path=str(OUTPUT / "app-after-switch.png"), full_page=True)
        browser.close()
