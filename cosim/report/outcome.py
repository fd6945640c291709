"""What building the report produced, section by section: the data the page is written from."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .figures import BrokenModule
from .provenance import Commit
from .runner import ScenarioRun
from .section import Plot, Section, SectionResult


@dataclass(frozen=True)
class Image:
    """A rendered plot: the plot and its SVG and PNG files (relative to the site folder)."""

    plot: Plot
    svg: str
    png: str


@dataclass(frozen=True)
class SectionOutcome:
    """One section: its scenario runs, what ``build`` returned and the images, or why it
    failed (``error``: the failed runs' messages or ``build``'s traceback)."""

    section: Section
    runs: tuple[ScenarioRun, ...]
    result: SectionResult | None = None
    images: tuple[Image, ...] = ()
    error: str | None = None


@dataclass(frozen=True)
class Page:
    """A page beside the index (errata, tracking range): title, file name, and its source
    (None if the source file was missing: then ``missing`` says which)."""

    title: str
    file: str
    source: Path
    missing: bool


@dataclass(frozen=True)
class ReportOutcome:
    """The whole report: sections, broken section modules, pages, provenance, wall time [s]."""

    out: Path
    sections: tuple[SectionOutcome, ...]
    broken: tuple[BrokenModule, ...]
    pages: tuple[Page, ...]
    commit: Commit
    versions: dict[str, str]
    machine: dict[str, str]
    wall_time_s: float

    @property
    def failed(self) -> bool:
        """Whether any section failed or any section module is broken."""
        return bool(self.broken) or any(s.error for s in self.sections)
