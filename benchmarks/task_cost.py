"""What one Dask task costs the client process: CPU time per task on a local cluster.

``cosim sweep``'s client process also runs the local cluster's scheduler and nannies; on a
2-core machine with 2 workers its CPU time is taken from the workers' runs. This benchmark
starts a 2-worker local cluster with the sweep's settings
(:data:`cosim.sweep_cluster.WORKER_SETTINGS`) and runs ``--tasks`` tasks that each sleep 50 ms
and return a one-element list, in two ways: all submitted at once, and
:data:`cosim.sweep_batches.IN_FLIGHT` per worker thread at a time, one more submitted as each
ends (as ``cosim sweep`` does); results come with ``as_completed(with_results=True)``. It
prints the wall time and the CPU time of all of this process's threads (client, scheduler,
nannies) per task, from psutil.

Run: ``python benchmarks/task_cost.py [--tasks 60] [--rounds 2]``.
"""
from __future__ import annotations

import argparse
import time

import psutil
from distributed import as_completed

from cosim.sweep_batches import IN_FLIGHT
from cosim.sweep_cluster import connect


def process_cpu_s() -> float:
    """CPU time [s] of all threads of this process so far."""
    times = psutil.Process().cpu_times()
    return times.user + times.system


def nap(i: int) -> list[int]:
    time.sleep(0.05)
    return [i]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tasks", type=int, default=60)
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()
    with connect(workers=2) as client:
        client.submit(nap, -1, pure=False).result()
        threads = sum(client.nthreads().values())
        for r in range(args.rounds):
            for how in ("all at once", f"{IN_FLIGHT} per thread at a time"):
                cpu, clock = process_cpu_s(), time.perf_counter()
                if how == "all at once":
                    futures = [client.submit(nap, i, pure=False) for i in range(args.tasks)]
                    done = [result for _, result in as_completed(futures, loop=client.loop, with_results=True)]
                else:
                    completions = as_completed(loop=client.loop, with_results=True)
                    submitted = min(args.tasks, IN_FLIGHT * threads)
                    for i in range(submitted):
                        completions.add(client.submit(nap, i, pure=False))
                    done = []
                    for _, result in completions:
                        done.append(result)
                        if submitted < args.tasks:
                            completions.add(client.submit(nap, submitted, pure=False))
                            submitted += 1
                assert sorted(x[0] for x in done) == list(range(args.tasks))
                wall, used = time.perf_counter() - clock, process_cpu_s() - cpu
                print(f"round {r + 1}, {how}: {args.tasks} tasks in {wall:.2f} s; this process's CPU "
                      f"{1e3 * used:.0f} ms, {1e3 * used / args.tasks:.1f} ms per task", flush=True)


if __name__ == "__main__":
    main()
