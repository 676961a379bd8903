"""The report as a document: blocks (headings, paragraphs, tables, figures) written as Markdown,
and as one self-contained HTML page rendered from that Markdown by Python-Markdown."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from markdown import Markdown
from markdown.extensions import Extension
from markdown.treeprocessors import Treeprocessor

DASH = "–"


@dataclass
class Table:
    header: list[str]
    rows: list[list[str]]
    #: The row shown in bold (the best), if any.
    bold: int | None = None


@dataclass
class Figure:
    path: Path
    caption: str


Block = tuple[str, Any]


def fmt_number(value: float | None, digits: int = 6) -> str:
    if value is None or not np.isfinite(value):
        return DASH
    return f"{value:.{digits}f}"


def plus_minus(mean: float, half: float, digits: int = 3) -> str:
    if not np.isfinite(half):
        return fmt_number(mean, digits)
    return f"{fmt_number(mean, digits)} ± {fmt_number(half, digits)}"


def distinct(values: Sequence[str]) -> str:
    """The values once each, in first-seen order, as ``a, b``."""
    return ", ".join(dict.fromkeys(values))


def duration(value: float) -> str:
    if not np.isfinite(value):
        return DASH
    hours, rest = divmod(value, 3600)
    return f"{value:.1f} s ({int(hours)} h {rest / 60:.1f} min)" if hours else f"{value:.1f} s"


def to_markdown(blocks: Sequence[Block], out_dir: Path) -> str:
    lines = []
    for kind, content in blocks:
        if kind == "h1":
            lines += [f"# {content}", ""]
        elif kind == "h2":
            lines += [f"## {content}", ""]
        elif kind == "p":
            lines += [content, ""]
        elif kind == "warning":
            lines += [f"> **Warning:** {content}", ""]
        elif kind == "verdict":
            lines += [f"**Verdict:** {content}", ""]
        elif kind == "table":
            cells = [[cell.replace("|", "\\|") for cell in row] for row in content.rows]
            if content.bold is not None:
                cells[content.bold] = [f"**{cell}**" for cell in cells[content.bold]]
            lines.append("| " + " | ".join(content.header) + " |")
            lines.append("|" + "---|" * len(content.header))
            lines += ["| " + " | ".join(row) + " |" for row in cells]
            lines.append("")
        elif kind == "figure":
            rel = content.path.relative_to(out_dir).as_posix()
            lines += [f"![{content.path.stem}]({rel})", "", f"*{content.caption}*", ""]
    return "\n".join(lines)


_STYLE = (
    "body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
    "table{border-collapse:collapse;margin:1em 0;font-size:90%;display:block;overflow-x:auto;"
    "max-width:100%}td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}"
    "th{max-width:9em;vertical-align:bottom}td:first-child,th{text-align:left}"
    "img{max-width:100%}figcaption{font-style:italic;margin-bottom:1em}"
    "blockquote{border-left:6px solid #e0a000;background:#fff6dc;margin:1em 0;"
    "padding:0.5em 1em}h1+p{font-size:115%}"
)


class _EmbeddedImages(Treeprocessor):
    """Replaces each image's relative path by its bytes (a data URI), so the page is one file
    that also renders in a tracker's artifact view."""

    def __init__(self, md: Markdown, folder: Path) -> None:
        super().__init__(md)
        self.folder = folder

    def run(self, root: Any) -> None:
        for image in root.iter("img"):
            data = base64.b64encode((self.folder / image.get("src")).read_bytes()).decode()
            image.set("src", f"data:image/png;base64,{data}")


class _Embed(Extension):
    def __init__(self, folder: Path) -> None:
        super().__init__()
        self.folder = folder

    def extendMarkdown(self, md: Markdown) -> None:  # noqa: N802 - Python-Markdown's API
        md.treeprocessors.register(_EmbeddedImages(md, self.folder), "embed_images", 0)


def to_html(text: str, title: str, folder: Path) -> str:
    """The Markdown ``text`` (figures relative to ``folder``) as one self-contained page."""
    body = Markdown(extensions=["tables", _Embed(folder)]).convert(text)
    return (
        f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
        f"</title><style>{_STYLE}</style></head><body>\n{body}\n</body></html>\n"
    )
