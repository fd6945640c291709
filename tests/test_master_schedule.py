"""The multi-rate step schedule (``cosim.master._Schedule``): computed before the run while
the lcm of the periods is small, pattern by pattern when coprime periods make it large; both
give the same phase at every base step, and the lazy one stays small."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from cosim import master


def _instances(*periods):
    order = [SimpleNamespace(name=f"i{m}", period=m) for m in periods]
    record = [SimpleNamespace(instance=s) for s in order]
    return order, record


def _names(phase):
    due, fast, publish = phase
    return ([s.name for s in due], [s.name for s in fast],
            [(s.name, len(r)) for s, r in publish])


def test_phases_follow_the_periods():
    """Period m steps at k % m == 0 and publishes at (k + 1) % m == 0 (typed from the rule)."""
    schedule = master._Schedule(*_instances(1, 2, 3))
    assert schedule.cycle == 6
    assert _names(schedule[0]) == (["i1", "i2", "i3"], ["i1"], [])
    assert _names(schedule[1]) == (["i1"], ["i1"], [("i2", 1)])
    assert _names(schedule[2]) == (["i1", "i2"], ["i1"], [("i3", 1)])
    assert _names(schedule[5]) == (["i1"], ["i1"], [("i2", 1), ("i3", 1)])
    assert _names(schedule[6]) == _names(schedule[0])


@pytest.mark.parametrize("periods", [(1, 4, 6), (1, 7, 11, 13), (2, 3, 5)])
def test_lazy_schedule_equals_the_precomputed_one(monkeypatch, periods):
    order, record = _instances(*periods)
    full = master._Schedule(order, record)
    monkeypatch.setattr(master, "MAX_PRECOMPUTED_PHASES", 1)
    lazy = master._Schedule(order, record)
    assert lazy._phases is None
    for k in range(3 * full.cycle):
        assert _names(lazy[k]) == _names(full[k]), k


def test_coprime_periods_do_not_precompute_their_lcm():
    """Periods 10007 and 10009 (primes): the lcm is about 1e8 phases; the lazy schedule holds
    a handful of patterns after a few hundred thousand steps."""
    schedule = master._Schedule(*_instances(1, 10007, 10009))
    assert schedule.cycle == 1 * 10007 * 10009
    for k in range(0, 300_000, 7):
        schedule[k]
        schedule[k + 10006]
    assert schedule._phases is None and len(schedule._patterns) <= 9
