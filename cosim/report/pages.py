"""The pages beside the figures: the errata and the tracking range, from their Markdown.

Rendered by the ``markdown`` package with its ``tables`` extension (the reports are mostly
GitHub-style tables) and ``fenced_code``; the Markdown files stay the one source.
"""
from __future__ import annotations

import markdown

from cosim.locations import CHECKOUT

from .folders import Folder
from .html import write_page
from .outcome import Page

#: (title, page file, source in the checkout) of each page.
PAGES = (("Errata of the thesis", "errata.html", CHECKOUT / "reports" / "errata.md"),
         ("Tracking range", "tracking-range.html", CHECKOUT / "reports" / "tracking_range.md"))


def to_html(text: str) -> str:
    """Markdown text as an HTML fragment (tables and fenced code understood)."""
    return markdown.markdown(text, extensions=["tables", "fenced_code"], output_format="html")


def write_pages(site: Folder) -> tuple[Page, ...]:
    """Write every page of :data:`PAGES` whose source exists into the site folder; the
    missing ones are returned with ``missing`` set (the index says so).

    Raises
    ------
    InputError
        A page cannot be written (:class:`cosim.report.folders.WriteError`).
    """
    pages = []
    for title, file, source in PAGES:
        p = Page(title, file, source, not source.is_file())
        if not p.missing:
            write_page(site, p, to_html(source.read_text(encoding="utf-8")))
        pages.append(p)
    return tuple(pages)
