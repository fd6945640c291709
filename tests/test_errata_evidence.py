"""Every errata entry's evidence runs and its checks pass (reports/errata_evidence.py).

A check is a computation that fails if the entry were not an erratum (reports/errata.md); the
slow entries run the measured closed loops and the benchmark.
"""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from reports import errata_evidence as evidence
from tests.thesis_text import needs_thesis_text

ERRATA_MD = Path(__file__).resolve().parents[1] / "reports" / "errata.md"


@pytest.fixture(autouse=True)
def _thesis_text():
    needs_thesis_text()


def _marks(number: int):
    return [pytest.mark.slow] if evidence.ENTRIES[number].slow else []


@pytest.mark.parametrize("number", [pytest.param(n, marks=_marks(n), id=f"entry-{n}")
                                    for n in sorted(evidence.ENTRIES)])
def test_entry_evidence_holds(number):
    ev = evidence.run(number)
    failed = [label for label, ok in ev.checks if not ok]
    assert ev.checks, f"entry {number} checks nothing"
    assert not failed, f"entry {number}: {failed}\n" + "\n".join(ev.lines)


def test_every_listed_entry_has_evidence_and_every_evidence_is_listed():
    listed = {int(n) for n in re.findall(r"^\| (\d+) \|", ERRATA_MD.read_text(encoding="utf-8"), re.M)}
    assert listed == set(evidence.ENTRIES)


def test_a_misquote_fails_its_check():
    ev = evidence.Evidence()
    ev.quote(r"\alpha &= \frac{+1}{(\theta_2 + \theta_3\cos(x_2))^2}")
    assert not ev.passed


def test_an_unknown_entry_is_refused(capsys):
    with pytest.raises(SystemExit) as stop:
        evidence.main(["--entry", "999"])
    assert stop.value.code == 2
    assert "no errata entry 999" in capsys.readouterr().err


def test_a_missing_thesis_text_is_one_error(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("THESIS_TEXT", str(tmp_path / "absent.txt"))
    evidence.thesis_text.cache_clear()
    try:
        with pytest.raises(SystemExit) as stop:
            evidence.main(["--entry", "21"])
    finally:
        monkeypatch.undo()
        evidence.thesis_text.cache_clear()
    assert stop.value.code == 2
    assert f"{tmp_path / 'absent.txt'}: the thesis text is not there" in capsys.readouterr().err


def test_the_command_line_prints_an_entry_and_its_checks(capsys):
    assert evidence.main(["--entry", "21"]) == 0
    out = capsys.readouterr().out
    assert "--- entry 21" in out and "[ok] k = -D22/D12" in out
