"""Rendering the report's blocks as Markdown and as a standalone HTML page."""

from __future__ import annotations

import html
from dataclasses import dataclass, field

import pandas as pd


@dataclass
class Block:
    """One piece of the report: a heading, a paragraph, a list, a table or a figure."""

    kind: str  # h1, h2, p, list, table, figure
    text: str = ""
    table: pd.DataFrame | None = None
    image: str = ""
    items: list[str] = field(default_factory=list)


def to_markdown(blocks: list[Block]) -> str:
    """The report as Markdown."""
    parts = []
    for b in blocks:
        if b.kind == "h1":
            parts.append(f"# {b.text}")
        elif b.kind == "h2":
            parts.append(f"## {b.text}")
        elif b.kind == "p":
            parts.append(b.text)
        elif b.kind == "list":
            parts.append("\n".join(f"- {item}" for item in b.items))
        elif b.kind == "table":
            parts.append(b.table.to_markdown(index=False))
        elif b.kind == "figure":
            parts.append(f"![{b.text}]({b.image})")
    return "\n\n".join(parts) + "\n"


def to_html(blocks: list[Block]) -> str:
    """The report as a standalone HTML page (figures beside it)."""
    body = []
    for b in blocks:
        if b.kind in ("h1", "h2"):
            body.append(f"<{b.kind}>{html.escape(b.text)}</{b.kind}>")
        elif b.kind == "p":
            body.append(f"<p>{html.escape(b.text)}</p>")
        elif b.kind == "list":
            items = "".join(f"<li>{html.escape(item)}</li>" for item in b.items)
            body.append(f"<ul>{items}</ul>")
        elif b.kind == "table":
            body.append(b.table.to_html(index=False, border=0, classes="t"))
        elif b.kind == "figure":
            body.append(
                f'<figure><img src="{b.image}" alt="{html.escape(b.text)}">'
                f"<figcaption>{html.escape(b.text)}</figcaption></figure>"
            )
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.45}"
        "table.t{border-collapse:collapse;font-size:12px}table.t td,table.t th{padding:2px 8px;"
        "border-bottom:1px solid #ddd;text-align:right}img{max-width:100%}"
    )
    return (
        f"<!doctype html><html><head><meta charset='utf-8'><title>report</title>"
        f"<style>{style}</style></head><body>{''.join(body)}</body></html>\n"
    )
