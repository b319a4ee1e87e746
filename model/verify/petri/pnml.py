"""The generated net as PNML (ISO/IEC 15909-2), the place/transition net grammar."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

from model.verify.petri.net import VARIABLES, Net, place

PNML_NS = "http://www.pnml.org/version-2009/grammar/pnml"
PTNET = "http://www.pnml.org/version-2009/grammar/ptnet"


def transition_name(t: object) -> str:
    """The readable name of an unfolded transition: its row label and the values it names."""
    return t.id.split("[", 1)[0].replace(f"t{t.row}", t.label, 1) + "[" + t.id.split("[", 1)[1]


def to_pnml(net: Net, name: str = "formation-agent-controller") -> str:
    """The net as a PNML document (initial marking: a newcomer)."""
    ET.register_namespace("", PNML_NS)
    root = ET.Element("pnml", xmlns=PNML_NS)
    node = ET.SubElement(root, "net", id="controller", type=PTNET)
    ET.SubElement(ET.SubElement(node, "name"), "text").text = name
    page = ET.SubElement(node, "page", id="page0")
    marked = {place(v, value) for v, value in zip(VARIABLES, net.initial, strict=True)}
    ids = {}
    for k, p in enumerate(net.places):
        ids[p] = f"p{k}"
        el = ET.SubElement(page, "place", id=ids[p])
        ET.SubElement(ET.SubElement(el, "name"), "text").text = p
        if p in marked:
            ET.SubElement(ET.SubElement(el, "initialMarking"), "text").text = "1"
    for k, t in enumerate(net.transitions):
        ids[t.id] = f"t{k}"
        el = ET.SubElement(page, "transition", id=ids[t.id])
        text = transition_name(t) + (f" if {t.conds}" if t.conds else "")
        ET.SubElement(ET.SubElement(el, "name"), "text").text = text
    for k, (src, dst, weight) in enumerate(net.arcs()):
        el = ET.SubElement(page, "arc", id=f"a{k}", source=ids[src], target=ids[dst])
        ET.SubElement(ET.SubElement(el, "inscription"), "text").text = str(weight)
    ET.indent(root, space=" ")
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def write(net: Net, path: Path) -> None:
    """Write the PNML file."""
    path.write_text(to_pnml(net), encoding="utf-8")
