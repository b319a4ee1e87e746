"""The browser view, started as the README says and driven in a real headless Chromium.

(Below the browser tests: the view's model under Mesa's own SolaraViz reset, the markers'
size at large N, the picture's two artists at any N, and the live plot's time axis.)

A user sets N and the formation, presses Reset, steps, goes until at rest, adds an agent and
watches it join, orders a switch, and reads the monitors. The test does the same, reads what
the page shows, and fails on any browser console error, any request to another host, and any
traceback in the page or in the server's log. A second browser test drives spatial mode at
N = 300 to rest (issue 25), within a deadline. Screenshots are kept in ``test-output/``.
"""

from __future__ import annotations

import base64
import io
import os
import re
import subprocess
import time
import urllib.request
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np
import pytest
from helpers import CHROMIUM, CHROMIUM_FLAGS, OUTPUT, free_port
from matplotlib.collections import LineCollection, PathCollection
from matplotlib.colors import to_hex
from mesa.experimental.scenarios import Scenario
from scipy import ndimage

from model.io.app_plots import MARKER_MAX, MARKER_MIN, formation_figure, plot_figure
from model.io.app_session import ViewModel
from model.io.draw import ROLE_COLOURS

ROOT = Path(__file__).resolve().parents[1]
SERVER_TROUBLE = re.compile(r"Traceback|Exception|Error|Could not load URL")

needs_chromium = pytest.mark.skipif(
    not os.path.exists(CHROMIUM),
    reason="Debian's chromium is not installed (scripts/test installs it when run as root)",
)


def colour_mask(png: bytes, role: str) -> np.ndarray:
    """Which pixels of a picture have a role's colour."""
    from PIL import Image

    code = ROLE_COLOURS[role].lstrip("#")
    want = np.array([int(code[i : i + 2], 16) for i in (0, 2, 4)])
    with Image.open(io.BytesIO(png)) as image:
        rgb = np.asarray(image.convert("RGB"), dtype=int)
    return (np.abs(rgb - want) < 12).all(axis=2)


def discs(png: bytes, role: str) -> int:
    """How many filled markers of a role's colour a picture shows."""
    # anti-aliased text and edges are thinner than a marker: an opening removes them
    mask = ndimage.binary_opening(colour_mask(png, role), structure=np.ones((3, 3)))
    labels, _ = ndimage.label(mask)
    sizes = np.bincount(labels.ravel())[1:]
    return int((sizes >= 6).sum())


@pytest.fixture(scope="module")
def server():
    """``./scripts/app`` on a free port, with no way out to the network; its log kept."""
    OUTPUT.mkdir(exist_ok=True)
    port = free_port()
    log_path = OUTPUT / "app-server.log"
    # Any fetch the server tries (Solara's CDN proxy, telemetry) fails at once and is logged.
    env = {
        **os.environ,
        "PORT": str(port),
        "HTTP_PROXY": "http://127.0.0.1:9",
        "HTTPS_PROXY": "http://127.0.0.1:9",
        "NO_PROXY": "",
    }
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(
            [str(ROOT / "scripts" / "app")], cwd=ROOT, env=env, stdout=log, stderr=log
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
    yield url, log_path
    proc.terminate()
    proc.wait(timeout=30)


class Watched:
    """A browser page with every request, console error and failed response recorded."""

    def __init__(self, browser, url: str) -> None:
        self.page = browser.new_page(viewport={"width": 1400, "height": 1000})
        self.requests: list[str] = []
        self.errors: list[str] = []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on(
            "console", lambda m: m.type == "error" and self.errors.append(f"console: {m.text}")
        )
        self.page.on("pageerror", lambda e: self.errors.append(f"page error: {e}"))
        self.page.on(
            "response",
            lambda r: r.status >= 400 and self.errors.append(f"HTTP {r.status}: {r.url}"),
        )
        self.page.goto(url)
        self.monitor("time").wait_for(timeout=90_000)

    def monitor(self, key: str):
        return self.page.locator(f'[data-monitor="{key}"] .monitor-value')

    def read(self, key: str) -> str:
        return self.monitor(key).inner_text().strip()

    def slider(self, label: str):
        return self.page.locator(".v-input__slider", has_text=label).locator('[role="slider"]')

    def set_slider(self, label: str, presses: int) -> None:
        """Move a slider with the arrow keys, as a user can."""
        knob = self.slider(label)
        knob.focus()
        for _ in range(presses):
            knob.press("ArrowRight")

    def choose(self, label: str, option: str) -> None:
        self.page.locator(".v-select", has_text=label).first.click()
        self.page.get_by_role("option", name=option, exact=True).click()

    def press(self, name: str) -> None:
        self.page.get_by_role("button", name=name, exact=True).click()

    def picture(self) -> bytes:
        """The formation picture exactly as the page holds it."""
        data = self.page.locator(".formation-picture img").first.evaluate(
            """async img => {
                const bytes = new Uint8Array(await (await fetch(img.src)).arrayBuffer());
                let text = "";
                for (const b of bytes) text += String.fromCharCode(b);
                return btoa(text);
            }"""
        )
        return base64.b64decode(data)

    def coloured(self) -> tuple[int, int]:
        """How many followers (blue or orange) and how many free agents (grey) are drawn."""
        png = self.picture()
        return discs(png, "right_follower") + discs(png, "left_follower"), discs(png, "free")

    def shot(self, name: str) -> None:
        self.page.screenshot(path=str(OUTPUT / name), full_page=True)

    def foreign_requests(self, url: str) -> list[str]:
        own = urlsplit(url).netloc
        return [
            r
            for r in self.requests
            if urlsplit(r).scheme in ("http", "https", "ws", "wss") and urlsplit(r).netloc != own
        ]


@needs_chromium
def test_a_user_resets_runs_adds_an_agent_and_switches(server):
    from playwright.sync_api import expect, sync_playwright

    url, log_path = server
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        a = Watched(browser, url)
        body = a.page.inner_text("body")
        assert "Page 0" not in body and "PAGE 0" not in body
        expect(a.page.get_by_text("agents N: 11")).to_be_visible()  # values shown undragged

        # N = 30, line, Reset
        a.set_slider("agents N", 19)
        expect(a.page.get_by_text("agents N: 30")).to_be_visible()
        a.choose("formation", "line")
        a.press("Reset")
        expect(a.monitor("formation")).to_have_text("line")
        expect(a.monitor("time")).to_have_text("0")
        assert a.read("state") == "running"
        a.shot("app-after-reset-n30.png")
        for _ in range(3):
            a.press("step")
        expect(a.monitor("time")).to_have_text("3", timeout=30_000)

        # another browser session has a model of its own
        b = Watched(browser, url)
        assert b.read("time") == "0"
        expect(b.page.get_by_text("agents N: 11")).to_be_visible()
        b.press("step")
        expect(b.monitor("time")).to_have_text("1", timeout=30_000)
        assert a.read("time") == "3"
        b.page.close()

        # go until at rest: 30 members in a line
        a.press("go until at rest")
        expect(a.monitor("state")).to_have_text("at rest", timeout=60_000)
        assert a.read("members") == "30"
        assert a.read("formation") == "line"
        assert int(a.read("messages")) > 0
        assert int(a.read("balance_maneuvers")) == int(a.read("leader_reassignments")) > 0
        assert float(a.read("time")) > 3
        assert a.coloured() == (29, 0), "29 followers drawn in colour, no free agent"
        for name in ("▶ go", "step", "go until at rest"):  # nothing to run, until ...
            expect(a.page.get_by_role("button", name=name, exact=True)).to_be_disabled()
        a.shot("app-at-rest.png")

        # an agent added at rest: the run resumes by itself and the agent joins
        a.set_slider("speed", 9)
        expect(a.page.get_by_text("speed (time units per frame): 10")).to_be_visible()
        a.press("add agent")
        expect(a.monitor("state")).to_have_text("running", timeout=30_000)
        expect(a.monitor("state")).to_have_text("at rest", timeout=60_000)
        assert a.read("members") == "31"
        assert a.coloured() == (30, 0), "the newcomer is drawn as a follower, not grey"
        a.shot("app-after-join.png")

        # a switch ordered at rest: the run resumes and the line becomes a wedge
        a.press("wedge")
        expect(a.page.get_by_text("ordered: wedge")).to_be_visible()
        expect(a.monitor("formation")).to_have_text("wedge", timeout=60_000)
        expect(a.monitor("state")).to_have_text("at rest", timeout=60_000)
        assert a.read("members") == "31"
        assert a.coloured() == (30, 0)
        a.shot("app-after-switch.png")

        body = a.page.inner_text("body")
        foreign = a.foreign_requests(url) + b.foreign_requests(url)
        errors = a.errors + b.errors
        browser.close()
    assert "Traceback" not in body
    assert foreign == [], f"requests to other hosts: {foreign}"
    assert errors == [], f"browser errors: {errors}"
    trouble = [line for line in log_path.read_text().splitlines() if SERVER_TROUBLE.search(line)]
    assert trouble == [], f"the server's log ({log_path}): {trouble}"


SPATIAL_N = 300
REST_DEADLINE = 180.0  # seconds; N = 300 goes to rest in about 10 s here


@needs_chromium
def test_a_spatial_run_of_300_agents_goes_to_rest_with_every_agent_a_member(server):
    """Spatial mode at N = 300: Reset, ▶ go at speed 20, at rest with all 300 agents joined."""
    from playwright.sync_api import expect, sync_playwright

    url, log_path = server
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
        a = Watched(browser, url)
        a.choose("mode", "spatial")
        a.set_slider("agents N", SPATIAL_N - 11)
        expect(a.page.get_by_text(f"agents N: {SPATIAL_N}", exact=True)).to_be_visible()
        a.press("Reset")
        expect(a.monitor("time")).to_have_text("0")
        assert a.read("members") == "1" and a.read("state") == "running"
        a.set_slider("speed", 19)
        expect(a.page.get_by_text("speed (time units per frame): 20")).to_be_visible()
        a.press("▶ go")
        deadline = time.monotonic() + REST_DEADLINE
        frames = set()  # the model times the page showed on its way to rest
        while (state := a.read("state")) != "at rest":
            frames.add(a.read("time"))
            assert state == "running", f"the run ended {state} with {a.read('members')} members"
            assert time.monotonic() < deadline, (
                f"not at rest after {REST_DEADLINE:g} s: t = {a.read('time')}, "
                f"{a.read('members')} of {SPATIAL_N} members"
            )
            a.page.wait_for_timeout(200)
        assert a.read("members") == str(SPATIAL_N)
        assert a.read("formation") == "wedge"
        assert len(frames) > 3, "the picture was redrawn on the way, not only at rest"
        assert a.page.locator(".formation-picture img").count() == 1
        png = a.picture()
        assert discs(png, "free") == 0, "no agent is drawn as free (grey) at rest"
        right, left = (int(colour_mask(png, r).sum()) for r in ("right_follower", "left_follower"))
        assert right > 300 and left > 300, "both arms are drawn in their colours"
        a.shot("app-spatial-n300-at-rest.png")
        body = a.page.inner_text("body")
        foreign, errors = a.foreign_requests(url), a.errors
        browser.close()
    assert "Traceback" not in body
    assert foreign == [], f"requests to other hosts: {foreign}"
    assert errors == [], f"browser errors: {errors}"
    trouble = [line for line in log_path.read_text().splitlines() if SERVER_TROUBLE.search(line)]
    assert trouble == [], f"the server's log ({log_path}): {trouble}"


def at_rest(**params) -> ViewModel:
    model = ViewModel(**params)
    model.run_to_rest()
    return model


def test_mesa_solaraviz_reset_builds_the_view_model_from_its_sliders():
    """Mesa's own reset passes scenario=Scenario(rng=seed): the view's model takes it."""
    import ipyvuetify as v
    import solara
    from mesa.visualization import Slider, SolaraViz

    seen = []

    def Recorder(model):
        seen.append(model)
        return solara.Text(f"N = {model.n_arrivals + 1}")

    page = SolaraViz(
        ViewModel(n_agents=11, rng=0),
        components=[(Recorder, 0)],
        model_params={
            "n_agents": Slider("agents N", 11, 1, 60, 1),
            "rng": Slider("seed", 0, 0, 99, 1),
        },
    )
    _, rc = solara.render(solara.AppLayout(children=[page]), handle_error=False)
    rc.find(v.Slider, label="agents N").widget.v_model = 30
    rc.find(v.Slider, label="seed").widget.v_model = 7
    rc.find(v.Btn, children=["Reset"]).widget.click()
    model = seen[-1]
    assert isinstance(model, ViewModel)
    assert (model.n_arrivals + 1, model.scenario.rng) == (30, 7)
    with pytest.raises(ValueError, match="give one seed"):
        ViewModel(rng=1, scenario=Scenario(rng=2))


def follower_pixels(fig) -> tuple[int, int]:
    """How many pixels of the picture show the right and the left followers' colours."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    png = buffer.getvalue()
    return tuple(int(colour_mask(png, role).sum()) for role in ("right_follower", "left_follower"))


def test_markers_scale_with_n_so_that_n_200_stays_readable():
    for n, overlap in ((3, False), (30, False), (200, True)):
        fig = formation_figure(at_rest(n_agents=n, arrival_interval=0, rng=0))
        ax = fig.axes[0]
        (x0, _), (x1, _) = ax.transData.transform([(0.0, 0.0), (1.0, 0.0)])
        spacing = abs(x1 - x0)  # pixels
        area = ax.collections[0].get_sizes()[0]  # points squared
        diameter = area**0.5 * fig.dpi / 72.0
        if n == 3:
            assert area == MARKER_MAX, "few agents: draw.py's full size"
        assert bool(diameter >= spacing) == overlap
        if overlap:  # the floor: an edgeless band of each role's colour
            assert area == MARKER_MIN
            markers = [c for c in ax.collections if not isinstance(c, LineCollection)]
            assert all(lw == 0 for c in markers for lw in c.get_linewidths())
    right, left = follower_pixels(fig)
    assert right > 300 and left > 300, "at N = 200 both arms show their colours"


def test_agents_are_one_scatter_and_links_one_line_collection_at_any_n():
    for n in (5, 300):
        model = at_rest(n_agents=n, arrival_interval=0, rng=0)
        ax = formation_figure(model).axes[0]
        links = [c for c in ax.collections if isinstance(c, LineCollection)]
        agents = [c for c in ax.collections if isinstance(c, PathCollection)]
        assert len(links) == len(agents) == 1 and len(ax.collections) == 2
        assert len(ax.lines) <= 1, "no Line2D per link (only the heading's invisible point)"
        assert len(agents[0].get_offsets()) == n
        assert len(links[0].get_segments()) == n - 1, "a chain of n members has n - 1 links"
        faces, edges = agents[0].get_facecolors(), agents[0].get_edgecolors()
        assert len(faces) == len(edges) == n
        assert to_hex(faces[0]) == ROLE_COLOURS["leader"] and to_hex(edges[0]) == "#ffffff"
        assert {to_hex(f) for f in faces[1:]} == {
            ROLE_COLOURS["right_follower"].lower(),
            ROLE_COLOURS["left_follower"].lower(),
        }
        assert {to_hex(e) for e in edges[1:]} == {"#000000"}


def test_the_live_plot_runs_on_model_time():
    model = at_rest(n_agents=5, rng=0)
    rows = model.datacollector.get_model_vars_dataframe()
    assert list(rows["time"]) == sorted(rows["time"]) and rows["time"].iloc[-1] == model.time
    assert set(np.arange(1.0, model.time + 1)) <= set(rows["time"]), "a row every time unit"
    fig = plot_figure(model)
    for ax in fig.axes:
        for line in ax.lines:
            assert list(line.get_xdata()) == list(rows["time"])
    assert fig.axes[1].get_xlabel() == "model time"
    assert fig.axes[0].lines[0].get_ydata()[-1] == model.network.total
