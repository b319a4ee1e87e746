"""The notebooks opened in JupyterLab, started by scripts/notebooks as the README says, in a real
headless Chromium: Run All Cells shows every figure, no error, and the page asks nothing of any
host but its own."""

from __future__ import annotations

import os
import shutil
import subprocess
import time
import urllib.request
from pathlib import Path
from urllib.parse import urlparse

import nbformat
import pytest
from helpers import CHROMIUM, CHROMIUM_FLAGS, OUTPUT, TINY_SWEEP, free_port

from batch import parse_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]
TOKEN = "formation-test"

pytestmark = pytest.mark.skipif(
    not os.path.exists(CHROMIUM),
    reason="Debian's chromium is not installed (scripts/test installs it when run as root)",
)


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """scripts/notebooks run from a directory holding out/default, FORMATION_RESULTS as the
    README types it; the notebooks served from a copy, so that autosave cannot touch the
    committed ones."""
    launch = tmp_path_factory.mktemp("launch")
    run_sweep(parse_sweep(TINY_SWEEP), launch / "out" / "default", workers=2, progress=False)
    served = tmp_path_factory.mktemp("served")
    shutil.copytree(ROOT / "notebooks", served / "notebooks", ignore=shutil.ignore_patterns("*.py"))
    port = free_port()
    env = {
        **os.environ,
        "FORMATION_RESULTS": "out/default",
        "PORT": str(port),
        "NOTEBOOKS_ROOT": str(served),
    }
    env.pop("MPLBACKEND", None)
    log = open(launch / "lab.log", "w")  # noqa: SIM115 (closed below)
    proc = subprocess.Popen(
        [str(ROOT / "scripts" / "notebooks"), f"--IdentityProvider.token={TOKEN}"],
        cwd=launch,
        env=env,
        stdout=log,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    base = f"http://127.0.0.1:{port}"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            urllib.request.urlopen(f"{base}/api/status?token={TOKEN}", timeout=2)
            break
        except OSError:
            time.sleep(0.5)
    else:
        proc.kill()
        pytest.fail("JupyterLab did not start within 120 s: " + (launch / "lab.log").read_text())
    yield base, launch
    proc.terminate()
    proc.wait(timeout=30)
    log.close()


@pytest.mark.parametrize("name", ["complexity.ipynb", "balance_and_leaders.ipynb"])
def test_run_all_cells_in_jupyterlab_shows_every_figure(lab, name):
    from playwright.sync_api import sync_playwright

    base, launch = lab
    expected = nbformat.read(ROOT / "notebooks" / name, as_version=4).metadata["formation"]
    OUTPUT.mkdir(exist_ok=True)
    hosts = set()
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.on("request", lambda request: hosts.add(urlparse(request.url).hostname))
        stem = Path(name).stem  # a workspace of its own: only this notebook open
        page.goto(f"{base}/lab/workspaces/{stem}/tree/notebooks/{name}?token={TOKEN}&reset")
        page.locator(".jp-NotebookPanel .jp-Cell").first.wait_for(timeout=90_000)
        kernel = page.get_by_text("Python 3 (ipykernel) | Idle")
        choose = page.get_by_role("button", name="Select", exact=True)
        kernel.or_(choose).first.wait_for(timeout=90_000)
        if choose.is_visible():  # JupyterLab may ask which kernel to start: the notebook's own
            choose.click()
        kernel.wait_for(timeout=90_000)
        page.get_by_role("menuitem", name="Run", exact=True).click()
        page.get_by_text("Run All Cells", exact=True).click()
        images = page.locator(".jp-OutputArea-output img")
        try:
            page.wait_for_function(
                "n => document.querySelectorAll('.jp-OutputArea-output img').length >= n",
                arg=expected["figures"],
                timeout=240_000,
            )
        finally:
            page.screenshot(path=str(OUTPUT / f"lab-{Path(name).stem}.png"), full_page=True)
        kernel.wait_for(timeout=240_000)
        text = page.locator(".jp-NotebookPanel").first.inner_text()
        page.screenshot(path=str(OUTPUT / f"lab-{Path(name).stem}.png"), full_page=True)
        assert images.count() == expected["figures"]
        for index in range(images.count()):
            box = images.nth(index).evaluate("img => [img.naturalWidth, img.naturalHeight]")
            assert box[0] > 300 and box[1] > 200
        assert "Traceback" not in text
        # an error stops Run All, so the later figures would be missing too; the first cell's
        # output says which results folder was used (scrolled back to, as cells off screen are
        # not in the page)
        page.locator(".jp-WindowedPanel-outer").first.evaluate("el => el.scrollTo(0, 0)")
        page.get_by_text(f"results: {launch / 'out' / 'default'}").wait_for(timeout=30_000)
        browser.close()
    assert hosts == {"127.0.0.1"}
