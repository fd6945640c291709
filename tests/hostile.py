"""What the hostile-input suites share: files outside the test's working folder that must
not change, and the one-line error a refused command must print.

A hostile case acts inside ``work`` (the folder the tool is pointed at) and plants links or
names that point into ``outside``; :meth:`Bystanders.assert_unchanged` then proves that
nothing outside ``work`` was written, truncated, created or removed.
"""
from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path


def _snapshot(folder: Path) -> dict[str, tuple[str, int, str]]:
    """Every entry under ``folder`` (links not followed): kind, mode and content hash."""
    seen: dict[str, tuple[str, int, str]] = {}
    for root, dirs, files in os.walk(folder, followlinks=False):
        for name in dirs + files:
            path = Path(root) / name
            info = path.lstat()
            rel = str(path.relative_to(folder))
            if path.is_symlink():
                seen[rel] = ("link", info.st_mode, os.readlink(path))
            elif path.is_dir():
                seen[rel] = ("dir", info.st_mode, "")
            else:
                seen[rel] = ("file", info.st_mode, hashlib.sha256(path.read_bytes()).hexdigest())
    return seen


@dataclass
class Bystanders:
    """A folder of files that a hostile input targets and that must stay as they were."""

    folder: Path
    _before: dict[str, tuple[str, int, str]] = field(default_factory=dict)

    def file(self, name: str, content: bytes = b"precious\n") -> Path:
        """A bystander file (created now, part of the snapshot)."""
        path = self.folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(content)
        self._before = _snapshot(self.folder)
        return path

    def snapshot(self) -> None:
        """Take the snapshot again (after the test added bystanders by other means)."""
        self._before = _snapshot(self.folder)

    def assert_unchanged(self) -> None:
        """AssertionError naming every entry written, created or removed outside ``work``."""
        after = _snapshot(self.folder)
        changed = sorted(k for k in self._before.keys() | after.keys()
                         if self._before.get(k) != after.get(k))
        assert not changed, f"entries outside the working folder changed: {changed}"


def bystanders(tmp_path: Path) -> Bystanders:
    """The ``outside`` folder of a test (``tmp_path/outside``), empty and snapshotted."""
    folder = tmp_path / "outside"
    folder.mkdir(exist_ok=True)
    return Bystanders(folder, _snapshot(folder))


def one_error_line(stderr: str, *words: str) -> str:
    """The single ``cosim: error:`` line of ``stderr``, checked to hold every word.

    AssertionError if stderr has a traceback, no such line, more than one, or a word missing.
    """
    assert "Traceback" not in stderr, stderr
    lines = [line for line in stderr.splitlines() if line.startswith("cosim: error:")]
    assert len(lines) == 1, stderr
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]
