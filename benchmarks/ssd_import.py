"""Benchmark: time of importing a generated SSD whose connections run through sub-systems,
against the number of connections (cosim.interop.ssp_import; it should grow linearly).

Two shapes, each a bare .ssd beside an empty placeholder FMU file (the import reads no FMU):

* ``fan-out``: one output ``src.y`` drives a sub-system connector ``sub.u`` that drives the
  input ``u`` of N components inside the sub-system (N + 1 connections, one signal);
* ``pairs``: N outputs each driving one input inside the sub-system through a connector of
  its own (2 N connections, N signals).

The figure is the process's CPU time (time.process_time) of ``import_ssp`` alone, the median
of three imports, so that other load on a shared machine counts little in it.
Usage: python benchmarks/ssd_import.py [--sizes 2500 5000 10000 20000]
"""
from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from cosim.interop.ssp_import import import_ssp

_HEAD = ('<?xml version="1.0" encoding="UTF-8"?>\n'
         '<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/'
         'SystemStructureDescription" name="bench" version="1.0">\n<ssd:System name="top">\n'
         '<ssd:Elements>\n')


def _component(name: str, connectors: list[tuple[str, str]]) -> str:
    body = "".join(f'<ssd:Connector name="{c}" kind="{kind}"/>' for c, kind in connectors)
    return (f'<ssd:Component name="{name}" source="x.fmu"><ssd:Connectors>{body}'
            f'</ssd:Connectors></ssd:Component>\n')


def _connection(start: tuple[str, str], end: tuple[str, str]) -> str:
    element = "".join(f' {side}Element="{e}"' for side, (e, _) in (("start", start), ("end", end)) if e)
    return (f'<ssd:Connection{element} startConnector="{start[1]}" '
            f'endConnector="{end[1]}"/>\n')


def _system(inner: list[str], connectors: list[str], inner_connections: list[str]) -> str:
    kinds = "".join(f'<ssd:Connector name="{c}" kind="input"/>' for c in connectors)
    return (f'<ssd:System name="sub"><ssd:Connectors>{kinds}</ssd:Connectors><ssd:Elements>\n'
            + "".join(inner) + '</ssd:Elements><ssd:Connections>\n' + "".join(inner_connections)
            + '</ssd:Connections></ssd:System>\n')


def fan_out(n: int) -> str:
    """One output driving ``n`` inputs inside a sub-system through one connector."""
    inner = [_component(f"c{k}", [("u", "input")]) for k in range(n)]
    inner_conn = [_connection(("", "u"), (f"c{k}", "u")) for k in range(n)]
    return (_HEAD + _component("src", [("y", "output")]) + _system(inner, ["u"], inner_conn)
            + '</ssd:Elements><ssd:Connections>\n' + _connection(("src", "y"), ("sub", "u"))
            + '</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n')


def pairs(n: int) -> str:
    """``n`` outputs, each driving one input inside a sub-system through its own connector."""
    inner = [_component(f"c{k}", [("u", "input")]) for k in range(n)]
    inner_conn = [_connection(("", f"u{k}"), (f"c{k}", "u")) for k in range(n)]
    outer = [_component(f"src{k}", [("y", "output")]) for k in range(n)]
    outer_conn = [_connection((f"src{k}", "y"), ("sub", f"u{k}")) for k in range(n)]
    return (_HEAD + "".join(outer) + _system(inner, [f"u{k}" for k in range(n)], inner_conn)
            + '</ssd:Elements><ssd:Connections>\n' + "".join(outer_conn)
            + '</ssd:Connections></ssd:System></ssd:SystemStructureDescription>\n')


def cpu_seconds(text: str) -> tuple[float, int]:
    """(median CPU time of three imports of ``text`` [s], connections of the scenario)."""
    with tempfile.TemporaryDirectory() as tmp:
        ssd = Path(tmp) / "bench.ssd"
        ssd.write_text(text)
        (Path(tmp) / "x.fmu").write_bytes(b"")
        times = []
        for _ in range(3):
            start = time.process_time()
            scenario = import_ssp(ssd)
            times.append(time.process_time() - start)
    return statistics.median(times), len(scenario.connections)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[2500, 5000, 10000, 20000])
    args = parser.parse_args()
    print(f"{'shape':<8} {'N':>6} {'connections':>11} {'CPU s':>8} {'us/connection':>13}")
    for name, make in (("fan-out", fan_out), ("pairs", pairs)):
        for n in args.sizes:
            seconds, connections = cpu_seconds(make(n))
            print(f"{name:<8} {n:>6} {connections:>11} {seconds:>8.3f} "
                  f"{1e6 * seconds / connections:>13.1f}")


if __name__ == "__main__":
    main()
