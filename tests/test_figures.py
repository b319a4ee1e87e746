"""The thesis's figures are drawn from runs and written as readable pictures."""

from __future__ import annotations

from PIL import Image

from analysis.figures import write_figures


def test_every_figure_is_written(tmp_path):
    paths = write_figures(tmp_path, frames_every=25.0)
    names = {p.name for p in paths}
    assert names == {
        "figure_4_1.png",
        "figure_4_2.png",
        "figure_4_3.png",
        "switches.png",
        "run.gif",
    }
    for path in paths:
        with Image.open(path) as image:
            assert image.width >= 600 and image.height >= 300
    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames > 5, "the animation shows the run, not one frame"
