"""How a sweep groups its runs into Dask tasks (cosim.sweep_batches): sizes worked out by
hand from the rule (a task of about TASK_SECONDS, at most remaining / (IN_FLIGHT * threads)
runs, one run while the run time is unknown)."""
from __future__ import annotations

import math

import pytest

from cosim import sweep_batches
from cosim.sweep_batches import Batches, batch_size


@pytest.fixture(autouse=True)
def half_second_tasks(monkeypatch):
    """The values the sizes below were worked out with, whatever the module's defaults."""
    monkeypatch.setattr(sweep_batches, "TASK_SECONDS", 0.5)
    monkeypatch.setattr(sweep_batches, "IN_FLIGHT", 2)


def test_one_run_while_the_run_time_is_unknown():
    assert batch_size(64, 2, None) == 1
    assert batch_size(64, 2, math.nan) == 1
    assert batch_size(64, 2, -1.0) == 1


def test_runs_of_no_measurable_time_go_by_share():
    assert batch_size(64, 2, 0.0) == 16  # ceil(64 / 4)


def test_no_run_left_is_refused():
    with pytest.raises(ValueError, match="remaining = 0"):
        batch_size(0, 2, 0.1)


def test_a_task_lasts_about_half_a_second():
    assert batch_size(62, 1, 0.07) == 7  # floor(0.5 / 0.07) = 7 < ceil(62 / 2) = 31
    assert batch_size(1000, 4, 0.001) == 125  # by share: ceil(1000 / 8) = 125 < 500


def test_long_runs_go_one_to_a_task():
    assert batch_size(64, 2, 2.0) == 1


def test_tasks_shrink_near_the_end():
    assert batch_size(9, 2, 0.01) == 3  # ceil(9 / 4) = 3 < 50
    assert batch_size(1, 2, 0.01) == 1


def test_no_threads_counts_as_one():
    assert batch_size(10, 0, 0.01) == 5  # ceil(10 / 2)


def test_every_run_given_once_in_order_and_sizes_follow_the_mean():
    batches = Batches(list(range(30)), threads=1)
    first = [batches.take(), batches.take()]
    assert first == [[0], [1]]
    batches.finished([0.1, math.nan])  # a lost run's NaN wall time does not count
    sizes = []
    taken = first[0] + first[1]
    while chunk := batches.take():
        sizes.append(len(chunk))
        taken += chunk
    assert taken == list(range(30))
    # mean 0.1 s: 5 a task while ceil(remaining / 2) >= 5; then ceil(remaining / 2)
    assert sizes == [5, 5, 5, 5, 4, 2, 1, 1]
    assert batches.take() == []
