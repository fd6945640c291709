"""What the native (C) and the Python controller FMUs do far outside their regions: the cases
of reports/controller_refusals.md and of tests/test_native_conformance_far.py.

Each :class:`Case` is one controller FMU (SdrePendubot, SdreIntegralPendubot, SmcPendubot,
SdreRotaryPendulum) in one configuration and mode, with parameters set in initialisation
mode (extreme values: 0, subnormal, tiny, huge, 1e308) or with extreme inputs held over the
run (huge angles and velocities, an uncontrollable configuration) on top of a motion near
upright. :func:`run_case` drives the FMU for :data:`STEPS` steps of :data:`STEP` s (set the
inputs, read every Real output, fmi2DoStep) and classifies what it did (:class:`Outcome`):
refused a parameter at fmi2Set* (``refused at set``), refused at
fmi2ExitInitializationMode (``refused at initialisation``), failed a read or a step with
fmi2Error (``fails a step``, with the step), entered a safe mode with fmi2Warning (``safe
mode``, with the step) or gave finite outputs throughout (``finite``).

Run: ``python reports/controller_refusals.py [--python-dir DIR] [--native-dir DIR]`` (the FMUs
of ``cosim build`` and ``cosim build --native``; without them both are built into a
temporary folder). Writes reports/controller_refusals.md.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run as a script from anywhere: the tests' FMI harness
    sys.path.insert(0, str(ROOT))

from fmpy.fmi1 import FMICallException  # noqa: E402

from cosim.no_follow import replacing_path  # noqa: E402
from tests.fmi_harness import instance  # noqa: E402

STEPS, STEP = 20, 1e-3
SET, INIT, FAILS, SAFE, FINITE = ("refused at set", "refused at initialisation", "fails a step",
                                  "safe mode", "finite")

CONTROLLERS = ("SdrePendubot", "SdreIntegralPendubot", "SmcPendubot", "SdreRotaryPendulum")
#: mode label -> the parameters that choose it
MODES = {"online rk4": dict(mode=0, online_update=0), "online euler": dict(mode=0, online_update=1),
         "algebraic": dict(mode=1), "lqr": dict(mode=2), "preview": dict(mode=3)}
OUTPUTS = {"SdrePendubot": ("tau", "e", "controllability", "J"),
           "SdreIntegralPendubot": ("tau", "e", "controllability", "J", "Phi"),
           "SmcPendubot": ("tau", "e", "controllability", "J", "sigma", "pseudo_control"),
           "SdreRotaryPendulum": ("V", "e", "controllability", "J")}


def pendubot_motion(t: float) -> dict[str, float]:
    """A Pendubot motion near upright and a slow reference."""
    return dict(q1=math.pi / 2 - 0.1 * math.cos(3 * t), q2=0.1 * math.cos(3 * t),
                dq1=0.3 * math.sin(3 * t), dq2=-0.3 * math.sin(3 * t),
                r=0.2 * math.sin(0.2 * t), dr=0.04 * math.cos(0.2 * t))


def rip_motion(t: float) -> dict[str, float]:
    """A rotary pendulum motion near upright and the thesis's reference 1.1 sin(0.2 t)."""
    return dict(theta=0.3 * math.sin(2 * t), alpha=0.05 * math.cos(5 * t),
                dtheta=0.6 * math.cos(2 * t), dalpha=-0.25 * math.sin(5 * t),
                r=1.1 * math.sin(0.2 * t), dr=0.22 * math.cos(0.2 * t))


def is_pendubot(controller: str) -> bool:
    return controller != "SdreRotaryPendulum"


@dataclass(frozen=True)
class Case:
    """One controller, configuration and mode, with ``params`` set in initialisation mode
    (in their order) and ``inputs`` held on top of the nominal motion; ``label`` names what
    is extreme."""

    controller: str
    configuration: int
    mode: str
    label: str
    params: dict = field(default_factory=dict)
    inputs: dict = field(default_factory=dict)

    @property
    def id(self) -> str:
        return f"{self.controller}-cfg{self.configuration}-{self.mode.replace(' ', '_')}-{self.label}"

    def settings(self) -> dict:
        return dict(configuration=self.configuration) | MODES[self.mode] | self.params


@dataclass(frozen=True)
class Outcome:
    """What one build did: ``kind`` (one of SET, INIT, FAILS, SAFE, FINITE), ``step`` (the
    step of FAILS and SAFE: the step whose read or fmi2DoStep failed or warned) and the first
    error or warning it logged, without the FMU and instance prefix (``message``)."""

    kind: str
    step: int | None = None
    message: str = ""

    def text(self) -> str:
        where = "" if self.step is None else f" at step {self.step}"
        return f"{self.kind}{where}" + (f": {self.message}" if self.message else "")


def _first(messages: list[tuple[str, str, str]], start: int) -> str:
    for _, status, text in messages[start:]:
        if status in ("WARNING", "ERROR", "FATAL"):
            return text.split("': ", 1)[-1]
    return ""


def run_case(fmu: Path, case: Case) -> Outcome:
    """Drive ``fmu`` through ``case`` and classify what it did (module docstring)."""
    motion = pendubot_motion if is_pendubot(case.controller) else rip_motion
    outputs = OUTPUTS[case.controller]
    with instance(fmu) as inst:
        sink = inst.sink  # its messages: a fresh list at each read
        inst.slave.enterInitializationMode()
        try:
            inst.set(**case.settings())
        except FMICallException:
            return Outcome(SET, None, _first(sink.messages, 0))
        try:
            inst.slave.exitInitializationMode()
        except FMICallException:
            return Outcome(INIT, None, _first(sink.messages, 0))
        start = len(sink.messages)  # warnings of the initialisation (P0_given ignored) are not a safe mode
        for k in range(STEPS):
            try:
                inst.set(**(motion(k * STEP) | case.inputs))
                inst.get(*outputs)
                inst.slave.doStep(k * STEP, STEP)
            except FMICallException:
                return Outcome(FAILS, k, _first(sink.messages, start))
            if _first(sink.messages, start):
                warned = _first(sink.messages, start)
                for j in range(k + 1, STEPS):  # the run goes on in the safe mode
                    try:
                        inst.set(**(motion(j * STEP) | case.inputs))
                        inst.get(*outputs)
                        inst.slave.doStep(j * STEP, STEP)
                    except FMICallException:
                        return Outcome(FAILS, j, _first(sink.messages, len(sink.messages) - 1))
                return Outcome(SAFE, k, warned)
        return Outcome(FINITE)


#: Numbers in messages that the two builds compute by different algorithms: the
#: controllability measure (LAPACK's SVD, a one-sided Jacobi SVD), max |P| of a diverged
#: Riccati state (both above P_max, which the message names exactly) and the spectral radius
#: and sub-step count of a stiff flow (numpy's eigenvalues, the native root finder).
_SOLVER_NUMBERS = re.compile(r"(controllability measure |max \|P\| = |spectral radius |"
                             r"1/s needs )([-+0-9.e]+|inf|nan)")


def comparable(message: str) -> tuple[str, list[str]]:
    """``message`` with its solver-computed numbers masked, and those numbers."""
    numbers = [m.group(2) for m in _SOLVER_NUMBERS.finditer(message)]
    return _SOLVER_NUMBERS.sub(lambda m: m.group(1) + "#", message), numbers


def _value(label: float) -> str:
    return f"{label:g}"


def cases() -> list[Case]:
    """Every case of the table: for each controller, configuration and mode it offers, each
    extreme parameter and each extreme input."""
    found = []
    for controller in CONTROLLERS:
        modes = [m for m in MODES if not (controller == "SmcPendubot" and m == "preview")]
        for configuration in (0, 1):
            for mode in modes:
                for label, params, inputs in _extremes(controller):
                    found.append(Case(controller, configuration, mode, label, params, inputs))
    return found


def _extremes(controller: str) -> list[tuple[str, dict, dict]]:
    """(label, parameters, inputs) of the extreme cases of ``controller``."""
    rows: list[tuple[str, dict, dict]] = []
    weights = ["Q1", "Q2", "Q3"] + ([] if controller == "SmcPendubot" else ["Q4"])
    if controller == "SdreIntegralPendubot":
        weights.append("Qi")
    for value in (0.0, 5e-324, 1e-300, 1e-4, 1e6, 1e300, 1e308):
        rows.append((f"R={_value(value)}", dict(R=value), {}))
    for name in weights:
        for value in (5e-324, 1e-300, 1e6, 1e300, 1e308):
            rows.append((f"{name}={_value(value)}", {name: value}, {}))
    for value in (0.0, 5e-324, 1e-300, 1.0, 1e308):
        rows.append((f"min_controllability={_value(value)}", dict(min_controllability=value), {}))
    rows.append(("min_controllability=1,on_failure=1", dict(min_controllability=1.0, on_failure=1), {}))
    for value in (5e-324, 1e-300, 1e308):
        rows.append((f"P_max={_value(value)}", dict(P_max=value), {}))
    rows.append(("P_max=5e-324,on_failure=2", dict(P_max=5e-324, on_failure=2), {}))
    for value in (5e-324, 1e308):
        rows.append((f"u_max={_value(value)}", dict(u_max=value), {}))
    for value in (5e-324, 1e308):
        rows.append((f"online_speed={_value(value)}", dict(online_speed=value), {}))
    rows.append(("preview_omega=1e308", dict(preview_omega=1e308), {}))
    if is_pendubot(controller):
        angle, rate, uncontrollable = "q2", "dq1", dict(q1=math.pi, q2=math.pi / 2, dq1=0.0, dq2=0.0)
    else:
        angle, rate, uncontrollable = "alpha", "dtheta", dict(alpha=math.pi / 2, dalpha=0.0)
    for name in (angle, rate, "r"):
        for value in (1e300, 1e8):
            rows.append((f"{name}={_value(value)}", {}, {name: value}))
    rows.append(("uncontrollable", {}, uncontrollable))
    rows.append(("uncontrollable,on_failure=1", dict(on_failure=1), uncontrollable))
    return rows


def table(python_dir: Path, native_dir: Path) -> list[tuple[Case, Outcome, Outcome]]:
    """Every case with the outcome of each build."""
    return [(case, run_case(python_dir / f"{case.controller}.fmu", case),
             run_case(native_dir / f"{case.controller}.fmu", case)) for case in cases()]


def _cell(outcome: Outcome) -> str:
    return outcome.text().replace("|", "\\|")


def _same(python: Outcome, native: Outcome) -> bool:
    """The same outcome, step and message, numbers computed by different algorithms masked."""
    return ((python.kind, python.step, comparable(python.message)[0])
            == (native.kind, native.step, comparable(native.message)[0]))


def _where(settings: list[tuple[int, str]], offered: list[tuple[int, str]]) -> str:
    """The configurations and modes of ``settings``, "every" when they are all ``offered``."""
    if sorted(settings) == sorted(offered):
        return "every"
    parts = []
    for configuration in (0, 1):
        modes = [m for c, m in settings if c == configuration]
        if modes:
            parts.append(f"{configuration}: " + ", ".join(modes))
    return "; ".join(parts)


def markdown(rows: list[tuple[Case, Outcome, Outcome]]) -> str:
    """The report: one section per controller, one row per case and outcome (the
    configurations and modes that gave it), and the cases where the builds differ."""
    same = sum(1 for _, p, n in rows if _same(p, n))
    out = ["# Controller refusals far outside the region: native and Python builds", "",
           "Generated by `python reports/controller_refusals.py` (the case table and the test",
           "that asserts it: `tests/test_native_conformance_far.py`). Each case runs "
           f"{STEPS} steps of {STEP:g} s",
           "(inputs set, every output read, fmi2DoStep) after its parameters are set in",
           "initialisation mode; inputs named in a case are held on top of a motion near upright.",
           "Outcomes: refused at set (fmi2Error at fmi2Set*), refused at initialisation",
           "(fmi2ExitInitializationMode), fails a step (fmi2Error at that step's read or",
           "fmi2DoStep), safe mode (fmi2Warning, the run goes on), finite (every output finite).",
           "",
           "The rules both builds follow: the parameter rules of `fmus/models/validation.py`",
           "(Q1.., Qi 0 or in [1e-6, 1e6]; R in [1e-4, 1e6]; min_controllability 0 or in",
           "[1e-12, 1]; online_speed >= 1e-6; preview_omega in [0, 1e4] rad/s), which the native",
           "generator reads from the Python slaves' declarations; every algebraic Riccati",
           "solution is used only when finite with a stable closed loop A - B R^-1 B^T P",
           "(`riccati.check_solution`, and `uams_stable` in C), else one message for both.",
           "Where the Riccati equation is this ill-conditioned (algebraic and preview modes at",
           "velocities of 1e8 rad/s or angles of 1e150 rad and more, the sliding mode's first",
           "block at the uncontrollable configuration), the two solvers (SLICOT's SB02MD, the",
           "native sign-function solver) may differ on whether a checked solution exists: there",
           "each build fails with that message or goes on.",
           "",
           "Before these rules (commit 00266eb), on a wider grid of the same kind 649 of 4252",
           "cases differed: R = 1e308 was refused at initialisation by the Python build (SB02MD:",
           "singular) and accepted by the native one (whose algebraic mode then failed at step",
           "16); SB02MD returned, for weights 1e10 to 1e12 apart, solutions whose closed loop had",
           "an eigenvalue with a positive real part, and the Python build used them unchecked;",
           "online_speed = 5e-324 and preview_omega = 1e300 ended the Python build with an",
           "internal ZeroDivisionError and OverflowError.", "",
           f"{same} of {len(rows)} cases: the same outcome, at the same step, with the same "
           "message (numbers computed by different algorithms masked: the controllability",
           "measure of an uncontrollable pair is round-off, max |P| of a diverged state is above",
           "the P_max both name).", "",
           "## Where the builds differ", "",
           "| controller | configuration | mode | case | Python | native |", "|---|---|---|---|---|---|"]
    out += [f"| {c.controller} | {c.configuration} | {c.mode} | `{c.label}` | {_cell(p)} | {_cell(n)} |"
            for c, p, n in rows if not _same(p, n)]
    out.append("")
    for controller in CONTROLLERS:
        mine = [(c, p, n) for c, p, n in rows if c.controller == controller]
        offered = sorted({(c.configuration, c.mode) for c, _, _ in mine})
        out += [f"## {controller}", "", "| case | configuration: modes | Python | native |",
                "|---|---|---|---|"]
        grouped: dict[tuple[str, str, str], list[tuple[int, str]]] = {}
        for case, python, native in mine:
            native_text = "the same" if _same(python, native) else _cell(native)
            grouped.setdefault((case.label, _cell(python), native_text), []).append(
                (case.configuration, case.mode))
        order = {label: k for k, label in reversed(list(enumerate(c.label for c, _, _ in mine)))}
        for (label, python_text, native_text), settings in sorted(grouped.items(),
                                                                   key=lambda item: order[item[0][0]]):
            out.append(f"| `{label}` | {_where(settings, offered)} | {python_text} | {native_text} |")
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--python-dir", type=Path, help="folder of the Python FMUs (cosim build)")
    parser.add_argument("--native-dir", type=Path, help="folder of the native FMUs (cosim build --native)")
    parser.add_argument("--out", type=Path, default=Path(__file__).with_suffix(".md"))
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="controller_refusals_") as work:
        python_dir, native_dir = args.python_dir, args.native_dir
        if python_dir is None:
            from builders.build import build_all
            python_dir = Path(work) / "python"
            build_all(python_dir, names=list(CONTROLLERS))
        if native_dir is None:
            from builders.native.build import build_all_native
            native_dir = Path(work) / "native"
            build_all_native(native_dir, names=list(CONTROLLERS), note=lambda text: None)
        text = markdown(table(python_dir, native_dir))
    with replacing_path(args.out) as out:  # a link planted at --out is replaced, not followed
        out.write(text.encode("utf-8"))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
