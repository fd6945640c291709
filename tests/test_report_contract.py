"""The report's section contract refuses what the page could not show honestly; fast, no FMU."""
from __future__ import annotations

import numpy as np
import pytest

from cosim.errors import InputError
from cosim.report.figures import discover
from cosim.report.html import _cell, _table
from cosim.report.section import (VERDICTS, Claim, Curve, MapData, Plot, Section, SectionError,
                                  SectionResult)

LINE = (Curve("q2", [0.0, 1.0], [0.0, 0.5]),)


@pytest.mark.parametrize("label", ["time", "time (s)", "", "time []", None])
def test_axis_label_without_unit_is_refused(label):
    with pytest.raises(SectionError, match="unit in brackets"):
        Plot("p", "t", label, "q2 [rad]", LINE)
    with pytest.raises(SectionError, match="unit in brackets"):
        Plot("p", "t", "time [s]", label, LINE)


def test_labels_with_units_and_pure_numbers_are_accepted():
    plot = Plot("link2", "Link 2", "time [s]", "controllability [-]", LINE)
    assert plot.kind == "line"


@pytest.mark.parametrize("verdict", ["Reproduced", "partly", "", "not  reproduced"])
def test_verdict_outside_the_three_is_refused(verdict):
    with pytest.raises(SectionError, match="verdict"):
        Claim("x", "y", verdict, "why")


def test_the_three_verdicts_are_accepted():
    assert [Claim("x", "y", v, "why").verdict for v in VERDICTS] == list(VERDICTS)


def test_map_plot_needs_its_data_and_a_matching_shape():
    with pytest.raises(SectionError, match="MapData"):
        Plot("m", "t", "x1 [rad]", "x2 [rad]", (), kind="map")
    with pytest.raises(SectionError, match="shape"):
        MapData([0, 1, 2], [0, 1], np.zeros((3, 2)), "measure [-]")
    with pytest.raises(SectionError, match="unit"):
        MapData([0, 1, 2], [0, 1], np.zeros((2, 3)), "measure")
    Plot("m", "t", "x1 [rad]", "x2 [rad]", (), kind="map",
         map=MapData([0, 1, 2], [0, 1], np.zeros((2, 3)), "measure [-]"))


def test_unknown_kind_uneven_curve_repeated_names_and_bad_key_are_refused():
    with pytest.raises(SectionError, match="kind"):
        Plot("p", "t", "time [s]", "q [rad]", LINE, kind="bar")
    with pytest.raises(SectionError, match="same number"):
        Curve("c", [0.0, 1.0], [0.0])
    plot = Plot("p", "t", "time [s]", "q [rad]", LINE)
    with pytest.raises(SectionError, match="repeat"):
        SectionResult((plot, plot), (), ())
    with pytest.raises(SectionError, match="Section key"):
        Section("fig 4.2", "Figure 4.2", "caption", 4.2, (), lambda r: None)
    with pytest.raises(SectionError, match="scenarios"):
        Section("fig-4-2", "Figure 4.2", "caption", 4.2, ["pendubot_sdre"], lambda r: None)


def test_table_cells_are_escaped_and_numbers_formatted():
    html = _table([{"a [rad]": 0.123456789, "b": "<script>"}, {"c [-]": float("nan")}])
    assert "<script>" not in html and "&lt;script&gt;" in html
    assert ">0.1235<" in html and ">nan<" in html
    assert "<th>a [rad]</th><th>b</th><th>c [-]</th>" in html
    assert _cell(True) == "<td>True</td>"


def test_discovery_orders_by_order_and_reports_broken_modules(tmp_path):
    (tmp_path / "b_late.py").write_text(
        "from cosim.report.section import Section\n"
        "SECTION = Section('late', 'Figure 9', 'c', 9.0, (), lambda r: None)\n")
    (tmp_path / "a_early.py").write_text(
        "from cosim.report.section import Section\n"
        "SECTION = Section('early', 'Figure 1', 'c', 1.0, (), lambda r: None)\n")
    (tmp_path / "c_raises.py").write_text("raise RuntimeError('broken on purpose')\n")
    (tmp_path / "d_no_section.py").write_text("X = 1\n")
    (tmp_path / "_private.py").write_text("raise RuntimeError('not a section module')\n")
    sections, broken = discover(tmp_path)
    assert [s.key for s in sections] == ["early", "late"]
    assert [b.module for b in broken] == ["c_raises", "d_no_section"]
    assert "broken on purpose" in broken[0].problem and "defines no SECTION" in broken[1].problem


def test_discovery_refuses_two_sections_with_one_key(tmp_path):
    for name in ("one", "two"):
        (tmp_path / f"{name}.py").write_text(
            "from cosim.report.section import Section\n"
            "SECTION = Section('same', 'Figure 1', 'c', 1.0, (), lambda r: None)\n")
    with pytest.raises(InputError, match="'same' is defined by more than one module"):
        discover(tmp_path)


def test_the_shipped_sections_are_discovered_without_broken_modules():
    sections, broken = discover()
    assert broken == []
    assert len({s.key for s in sections}) == len(sections)
