"""The whole report: discover the sections, run their scenarios, build, draw and write.

:func:`build_report` is what ``cosim report`` runs. A failing scenario or a section whose
``build`` raises makes that section show the failure; the others still build, and
:attr:`ReportOutcome.failed` tells the command to exit non-zero at the end.
"""
from __future__ import annotations

import shutil
import sys
import time
import traceback
from pathlib import Path
from typing import Sequence

from cosim.errors import InputError

from . import figures, provenance
from .html import write_index
from .outcome import Image, ReportOutcome, SectionOutcome
from .pages import write_pages
from .plots import render
from .runner import ScenarioRun, missing_fmus, run_scenario
from .section import Section, SectionResult

FIGURES = "figures"


def select(sections: list[Section], only: Sequence[str] | None) -> list[Section]:
    """The sections whose keys are in ``only`` (all when None or empty).

    Raises
    ------
    InputError
        A key in ``only`` that no section has (the message lists the keys there are).
    """
    if not only:
        return sections
    keys = [s.key for s in sections]
    unknown = [k for k in only if k not in keys]
    if unknown:
        raise InputError(f"--only {' '.join(unknown)}: no such section; sections are "
                         f"{', '.join(keys) or '(none)'}")
    return [s for s in sections if s.key in only]


def check_fmus_built(sections: list[Section], fmu_dir: Path) -> None:
    """Refuse to start when FMUs the scenarios name are not in ``fmu_dir``.

    Raises
    ------
    InputError
        Naming the missing FMUs, the folder, and ``cosim build``.
    """
    missing: dict[str, list[str]] = {}
    for name in dict.fromkeys(n for s in sections for n in s.scenarios):
        for fmu in missing_fmus(name, fmu_dir):
            missing.setdefault(fmu, []).append(name)
    if missing:
        listed = "; ".join(f"{fmu}.fmu (for {', '.join(names)})" for fmu, names in missing.items())
        raise InputError(f"the FMUs are not built: {fmu_dir} lacks {listed}; run `cosim build` "
                         "first (or give --fmu-dir)")


def _run_all(names: list[str], cache: Path, fmu_dir: Path, rerun: bool,
             show_progress: bool) -> dict[str, ScenarioRun]:
    from tqdm import tqdm

    runs: dict[str, ScenarioRun] = {}
    disable = None if show_progress else True  # None: shown on a terminal only (not in CI logs)
    with tqdm(total=len(names), unit="scenario", file=sys.stderr, disable=disable,
              position=0) as outer:
        for name in names:
            outer.set_description(Path(name).stem)
            with tqdm(unit="step", file=sys.stderr, disable=disable, leave=False,
                      position=1) as inner:
                def progress(done: int, total: int) -> None:
                    inner.total = total
                    inner.update(done - inner.n)
                runs[name] = run_scenario(name, cache, fmu_dir, rerun, progress)
            outer.update(1)
    return runs


def _build_section(section: Section, runs: dict[str, ScenarioRun], out: Path) -> SectionOutcome:
    mine = tuple(runs[n] for n in section.scenarios)
    failed = [r for r in mine if r.error]
    if failed:
        return SectionOutcome(section, mine, error="\n".join(
            f"scenario {r.name} failed: {r.error}" for r in failed))
    try:
        result = section.build({r.name: r.result for r in mine})
        if not isinstance(result, SectionResult):
            raise TypeError(f"build returned {type(result).__name__}; expected SectionResult")
        images = []
        for plot in result.plots:
            svg, png = render(plot, out / FIGURES, f"{section.key}-{plot.name}")
            images.append(Image(plot, svg.relative_to(out).as_posix(), png.relative_to(out).as_posix()))
    except Exception:  # a section's bug shows in its section; the others still build
        return SectionOutcome(section, mine, error=f"build of section {section.key} raised:\n"
                              + traceback.format_exc())
    return SectionOutcome(section, mine, result, tuple(images))


def build_report(out: Path, fmu_dir: Path, cache: Path, only: Sequence[str] | None = None,
                 rerun: bool = False, sections_dir: Path | None = None,
                 show_progress: bool = True) -> ReportOutcome:
    """Build the report into ``out`` (``index.html``, ``style.css``, ``figures/``, the pages).

    Parameters
    ----------
    out : Path
        The site folder; its ``figures/`` is replaced.
    fmu_dir : Path
        The built FMUs (``cosim build``).
    cache : Path
        The scenario runs' cache (:mod:`cosim.report.runner`).
    only : sequence of str, optional
        Section keys to build (default: all).
    rerun : bool
        Run every scenario even if its cached result is up to date.
    sections_dir : Path, optional
        A folder of section modules instead of :mod:`cosim.report.figures`.
    show_progress : bool
        Progress bars on stderr (scenarios done, steps within a scenario) when it is a terminal.

    Raises
    ------
    InputError
        An unknown ``--only`` key, two sections with one key, or FMUs not built; raised
        before anything runs. Failures of runs and sections are in the outcome instead.
    """
    clock = time.perf_counter()
    found, broken = figures.discover(sections_dir)
    sections = select(found, only)
    check_fmus_built(sections, fmu_dir)
    names = list(dict.fromkeys(n for s in sections for n in s.scenarios))
    runs = _run_all(names, cache, fmu_dir, rerun, show_progress)
    shutil.rmtree(out / FIGURES, ignore_errors=True)
    outcomes = tuple(_build_section(s, runs, out) for s in sections)
    out.mkdir(parents=True, exist_ok=True)
    pages = write_pages(out)
    report = ReportOutcome(out, outcomes, tuple(broken), pages, provenance.commit(),
                           provenance.package_versions(), provenance.machine(),
                           time.perf_counter() - clock)
    write_index(report)
    return report


def summary(report: ReportOutcome) -> str:
    """One line: sections built and failed, scenarios ran, reused and failed, wall time."""
    runs = [r for o in report.sections for r in o.runs]
    unique = {r.name: r for r in runs}.values()
    ran = sum(1 for r in unique if not r.reused and not r.error)
    reused = sum(1 for r in unique if r.reused)
    failed_runs = sum(1 for r in unique if r.error)
    failed = sum(1 for o in report.sections if o.error)
    broken = f", {len(report.broken)} broken section modules" if report.broken else ""
    count = f"{len(report.sections)} section" + ("" if len(report.sections) == 1 else "s")
    return (f"{report.out / 'index.html'}: {count} ({failed} failed{broken}); "
            f"scenarios: {ran} ran, {reused} reused, {failed_runs} failed; "
            f"{report.wall_time_s:.1f} s")
