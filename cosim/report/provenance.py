"""Where a report's numbers come from: the code's commit, package versions, the machine.

Shown on the report's page, so a reader can tell which code on which machine measured what.
"""
from __future__ import annotations

import os
import platform
import subprocess
from dataclasses import dataclass

from cosim.locations import CHECKOUT
from cosim.results import versions

#: Packages the report itself uses, beside those a run records (:data:`cosim.results.PACKAGES`).
REPORT_PACKAGES: tuple[str, ...] = ("matplotlib", "markdown")


@dataclass(frozen=True)
class Commit:
    """The checkout's commit (``"unknown"`` outside a git checkout) and whether it has changes."""

    sha: str
    dirty: bool

    def describe(self) -> str:
        """``sha`` plus ``" (with uncommitted changes)"`` when dirty."""
        return self.sha + (" (with uncommitted changes)" if self.dirty else "")


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(["git", "-C", str(CHECKOUT), *args], capture_output=True,
                              text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return done.stdout if done.returncode == 0 else None


def commit() -> Commit:
    """The commit of the checkout this package runs from, and whether its tree is dirty
    (``git status --porcelain`` lists anything)."""
    sha = _git("rev-parse", "HEAD")
    if sha is None:
        return Commit("unknown (not a git checkout)", False)
    status = _git("status", "--porcelain")
    return Commit(sha.strip(), bool(status and status.strip()))


def package_versions() -> dict[str, str]:
    """Python and the versions of the packages the runs and the report use."""
    return versions(REPORT_PACKAGES)


def machine() -> dict[str, str]:
    """Platform, processor, CPU count (and how many this process may use); Python is in
    :func:`package_versions`."""
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {"platform": platform.platform(), "processor": platform.machine(),
            "cpus": f"{os.cpu_count()} ({usable} usable by this process)"}
