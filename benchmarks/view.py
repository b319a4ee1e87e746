"""The browser view at scale (issue 25): what a frame costs in spatial mode, and frames a second.

Three figures, each of a spatial wedge (seed 0):
- ``formation_figure`` and its PNG (what the page is sent) at N = 100, 500 and 1,000, mid-run
  (half the agents members, messages in flight) and at rest, median of 5;
- frames a second of the view's own frame loop driven without a browser (the runner of
  model/io/app.py: one time unit per frame at speed 1, the formation picture each frame, the
  live plot at most once per PLOT_INTERVAL, FRAME_INTERVAL between frames), and where it goes,
  from the start and from 80% of the agents members (the picture's worst case);
- frames a second in headless Chromium (``browser``): ``./scripts/app`` started on a free
  port, mode spatial, N set with the slider, Reset, ▶ go at speed 1; the time monitor read
  10 s apart gives the frames shown (one time unit each).

Run: .venv/bin/python benchmarks/view.py [--quick] [browser [N ...]]   (browser default 500)
"""

from __future__ import annotations

import io
import os
import socket
import statistics
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from matplotlib.figure import Figure

from model.io.app import FRAME_INTERVAL
from model.io.app_plots import PLOT_INTERVAL, formation_figure, plot_figure
from model.io.app_session import ViewModel, ViewSession

ROOT = Path(__file__).resolve().parents[1]


def png(fig: Figure) -> bytes:
    """The figure as the page is sent it (solara.FigureMatplotlib with format="png")."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def spatial(n: int) -> ViewModel:
    """A spatial wedge of n agents, as the view's Reset builds it."""
    return ViewModel(n_agents=n, mode="spatial", formation="wedge", rng=0)


def timed(work: object, repeats: int = 5) -> float:
    """The median wall seconds of calling work()."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def figure_times(n: int) -> None:
    """Print formation_figure's and its PNG's time at n, mid-run and at rest."""
    model = spatial(n)
    while model.running and len(model.members) < n // 2:
        model.step()
    for label in ("mid-run", "at rest"):
        if label == "at rest":
            model.run_to_rest()
        draw = timed(lambda: formation_figure(model))
        fig = formation_figure(model)
        encode = timed(lambda fig=fig: png(fig))
        print(
            f"  N={n:>5,} {label:<8} members {len(model.members):>5}  formation_figure "
            f"{draw * 1000:6.1f} ms  + PNG {encode * 1000:6.1f} ms  "
            f"= {(draw + encode) * 1000:6.1f} ms"
        )


def frame_rate(n: int, seconds: float, members: float = 0.0) -> None:
    """Print the frames a second of the view's frame loop at n, without a browser.

    With ``members`` > 0 the run first steps (undrawn) until that share of n are members.
    """
    session = ViewSession({"n_agents": n, "mode": "spatial", "formation": "wedge", "rng": 0})
    while session.read(lambda m: m.running and len(m.members) < members * n):
        session.step()
    parts = {"advance": 0.0, "formation": 0.0, "live plot": 0.0, "pause": 0.0}
    frames, last_plot = 0, -PLOT_INTERVAL
    start = time.perf_counter()
    while time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        if not session.advance(session.generation, 1):
            break
        t1 = time.perf_counter()
        png(session.read(formation_figure))
        t2 = time.perf_counter()
        if t2 - last_plot >= PLOT_INTERVAL:
            png(session.read(plot_figure))
            last_plot = time.perf_counter()
        t3 = time.perf_counter()
        time.sleep(FRAME_INTERVAL)
        t4 = time.perf_counter()
        frames += 1
        for key, dt in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3), strict=True):
            parts[key] += dt
    wall = time.perf_counter() - start
    shares = ", ".join(f"{k} {v / frames * 1000:.0f} ms" for k, v in parts.items())
    print(
        f"  N={n:>5,} {'from the start' if members == 0 else f'from {members:.0%} members'}: "
        f"{frames / wall:.2f} frames/s over {wall:.0f} s "
        f"(members {session.read(lambda m: len(m.members))}); per frame: {shares}"
    )


def free_port() -> int:
    """A TCP port free on this host now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def browser_rate(n: int, seconds: float = 10.0) -> None:
    """Print the frames a second headless Chromium shows while ▶ go runs at n (speed 1)."""
    from playwright.sync_api import expect, sync_playwright

    sys.path.insert(0, str(ROOT / "tests"))
    from helpers import CHROMIUM, CHROMIUM_FLAGS

    port = free_port()
    env = {**os.environ, "PORT": str(port)}
    server = subprocess.Popen(
        [str(ROOT / "scripts" / "app")],
        cwd=ROOT,
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    url = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.monotonic() + 120
        while True:
            try:
                urllib.request.urlopen(url, timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise RuntimeError("the app did not start within 120 s") from None
                time.sleep(0.5)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_FLAGS)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(url)

            def monitor(key: str):  # a playwright Locator
                return page.locator(f'[data-monitor="{key}"] .monitor-value')

            monitor("time").wait_for(timeout=90_000)
            page.locator(".v-select", has_text="mode").first.click()
            page.get_by_role("option", name="spatial", exact=True).click()
            knob = page.locator(".v-input__slider", has_text="agents N").locator('[role="slider"]')
            knob.focus()
            for _ in range(n - 11):
                knob.press("ArrowRight")
            expect(page.get_by_text(f"agents N: {n}", exact=True)).to_be_visible()
            page.get_by_role("button", name="Reset", exact=True).click()
            expect(monitor("time")).to_have_text("0", timeout=60_000)

            def window(label: str) -> None:
                page.get_by_role("button", name="▶ go", exact=True).click()
                start = monitor("time").inner_text()
                expect(monitor("time")).not_to_have_text(start, timeout=60_000)
                t0, wall0 = float(monitor("time").inner_text()), time.monotonic()
                page.wait_for_timeout(seconds * 1000)
                t1, wall1 = float(monitor("time").inner_text()), time.monotonic()
                page.get_by_role("button", name="❚❚ pause", exact=True).click()
                print(
                    f"  N={n:>5,} {label}: {(t1 - t0) / (wall1 - wall0):.2f} frames/s in "
                    f"Chromium (model time {t0:g} to {t1:g} in {wall1 - wall0:.1f} s, "
                    f"{monitor('members').inner_text()} members)",
                    flush=True,
                )

            window("from the start")
            # most agents members (the picture's worst case): go until at rest, paused there
            page.get_by_role("button", name="go until at rest", exact=True).click()
            deadline = time.monotonic() + 300
            while int(monitor("members").inner_text()) < 0.8 * n:
                if time.monotonic() > deadline:
                    raise RuntimeError(f"fewer than {0.8 * n:g} members after 300 s")
                page.wait_for_timeout(50)
            page.get_by_role("button", name="❚❚ pause", exact=True).click()
            expect(page.get_by_role("button", name="▶ go", exact=True)).to_be_visible()
            window("most agents members")
            browser.close()
    finally:
        server.terminate()
        server.wait(timeout=30)


def main() -> None:
    """Print the view's figures (``--quick``: N = 100 only; ``browser [N ...]``: Chromium too)."""
    args = sys.argv[1:]
    quick = "--quick" in args
    sizes = (100,) if quick else (100, 500, 1000)
    print("## the formation picture, spatial wedge, seed 0 (median of 5)")
    for n in sizes:
        figure_times(n)
    print("## the view's frame loop without a browser (speed 1, spatial wedge, seed 0)")
    for n in sizes:
        for members in (0.0, 0.8):
            frame_rate(n, 5.0 if quick else 10.0, members)
    if "browser" in args:
        print("## frames a second in headless Chromium (speed 1, spatial wedge, seed 0)")
        for n in [int(a) for a in args if a.isdigit()] or [500]:
            browser_rate(n)
    print()


if __name__ == "__main__":
    main()
