"""Writing the net's files (PNML, Graphviz) and its section of ``docs/verification.md``."""

from __future__ import annotations

from pathlib import Path

from model.verify.docs import fill_region
from model.verify.petri import draw, pnml
from model.verify.petri.checks import report
from model.verify.petri.net import build

BEGIN, END = "<!-- petri:begin -->", "<!-- petri:end -->"
PNML_NAME = "controller.pnml"


def write_net(folder: Path) -> list[Path]:
    """The PNML file and the drawings, written into the folder."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / PNML_NAME
    pnml.write(build(), path)
    return [path, *draw.write_all(folder)]


def section() -> str:
    """The net's section of the record."""
    return "\n".join(report().lines())


def with_section(text: str, body: str) -> str:
    """The document with the net's region replaced."""
    return fill_region(text, BEGIN, END, body)


def write_docs(path: Path) -> None:
    """Fill the net's section into the document."""
    path.write_text(with_section(path.read_text(encoding="utf-8"), section()), encoding="utf-8")
