"""How many runs of a sweep go into one Dask task: guided self-scheduling with a time target.

Each task costs Dask time of its own: sending the task, starting it, reporting its end and
fetching its result, on the client, the scheduler and the worker, and a run that overlaps
that work runs slower. For runs of tens of milliseconds it is a large part of each run
(measured in reports/benchmarks.md, "Sweeps"). A sweep therefore gives its workers tasks of
several runs, sized by :meth:`Batches.take`:

* the tasks given before any run has finished (:data:`IN_FLIGHT` per worker thread) hold one
  run each, since how long a run takes is not known yet;
* afterwards a task holds ``floor(TASK_SECONDS / t)`` runs, where ``t`` [s] is the mean wall
  time of the runs finished so far, so that a task lasts about :data:`TASK_SECONDS`;
* and at most ``ceil(remaining / (IN_FLIGHT * threads))`` runs (guided self-scheduling): the
  tasks shrink as the sweep nears its end, so that no worker is left with a long task while
  the others have nothing to do.

A fixed number of runs per task can be asked instead (``Batches(..., size=n)``,
``sweep.run(..., runs_per_task=n)``): every task then holds ``n`` runs (the last one the
rest), whatever the run times, so that which runs share a task does not depend on the speed
of the machine (tests that need tasks of several runs use it).

A task's runs are consecutive in the order the sweep gives them. Which runs share a task
changes no row: each row is computed from its own run alone (:func:`cosim.sweep_worker.run_one`).
"""
from __future__ import annotations

import math
from typing import Generic, Sequence, TypeVar

#: The wall time a task of several runs aims at [s]: long beside Dask's own time per task,
#: short enough for rows (and the progress bar) to arrive often and for a lost worker to
#: lose little.
TASK_SECONDS = 0.5
#: Tasks submitted per worker thread at a time: one running, one waiting behind it.
IN_FLIGHT = 2

T = TypeVar("T")


def batch_size(remaining: int, threads: int, mean_run_s: float | None) -> int:
    """The number of runs in the next task.

    Parameters
    ----------
    remaining : int
        Runs not yet given to a task (>= 1).
    threads : int
        Worker threads of the cluster (values below 1 count as 1).
    mean_run_s : float or None
        Mean wall time of the runs finished so far [s]; None (or not finite, or negative)
        before any.

    Returns
    -------
    int
        ``min(floor(TASK_SECONDS / mean_run_s), ceil(remaining / (IN_FLIGHT * threads)))``
        (the first term left out for a mean of 0), at least 1 and at most ``remaining``; 1
        while ``mean_run_s`` is unknown.

    Raises
    ------
    ValueError
        ``remaining`` < 1.
    """
    if remaining < 1:
        raise ValueError(f"batch_size: remaining = {remaining}, expected at least 1 run")
    if mean_run_s is None or not math.isfinite(mean_run_s) or mean_run_s < 0:
        return 1
    by_share = math.ceil(remaining / (IN_FLIGHT * max(1, threads)))
    by_time = math.floor(TASK_SECONDS / mean_run_s) if mean_run_s > 0 else by_share
    return max(1, min(by_time, by_share, remaining))


class Batches(Generic[T]):
    """The runs of a sweep still to give to tasks, handed out by :func:`batch_size`, or
    ``size`` to a task when given; :attr:`threads` may be changed as workers join or leave.

    Raises
    ------
    ValueError
        ``size`` is given and not a whole number >= 1.
    """

    def __init__(self, runs: Sequence[T], threads: int, size: int | None = None):
        if size is not None and (isinstance(size, bool) or not isinstance(size, int) or size < 1):
            raise ValueError(f"Batches: size = {size!r}, expected a whole number of runs >= 1")
        self.size = size
        self._runs = list(runs)
        self._next = 0
        self.threads = max(1, threads)
        self._seconds = 0.0
        self._timed = 0

    @property
    def remaining(self) -> int:
        """Runs not yet given to a task."""
        return len(self._runs) - self._next

    def take(self) -> list[T]:
        """The runs of the next task (consecutive), or [] when every run has been given."""
        if not self.remaining:
            return []
        mean = self._seconds / self._timed if self._timed else None
        n = self.size or batch_size(self.remaining, self.threads, mean)
        chunk = self._runs[self._next:self._next + n]
        self._next += n
        return chunk

    def finished(self, wall_times_s: Sequence[float]) -> None:
        """Count the wall times [s] of finished runs into the mean (non-finite ones are not)."""
        for t in wall_times_s:
            if math.isfinite(t) and t >= 0:
                self._seconds += t
                self._timed += 1
