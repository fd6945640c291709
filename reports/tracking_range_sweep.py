"""Tracking range of the Pendubot controllers, as a sequence of sweeps of FMU runs.

The same question as ``reports/tracking_range.py`` (table: ``reports/tracking_range.md``):
the largest amplitude A of chi_ref = A sin(0.2 t) that a controller tracks with link 2
upright. "Tracks" means: the run of one full period of the reference (31.416 s, a whole
number of 1 ms steps) completes (an FMU error or a non-finite value fails it), link 2 stays
within 0.05 rad of upright after 5 s (metric ``upright``: max |q1 + q2 - pi/2| over t > 5 s,
the sweep's criterion) and the rms of q2 - chi after 5 s (metric ``track``) is below 25 % of
A. The largest such A is found by bisection between 0.05 and 3 rad to 0.01 rad (assuming a
single pass/fail boundary).

Each bisection round is one sweep per controller FMU whose runs are zipped pairs
(``controller.mode``, ``reference.A``): the current midpoint of every (controller, mode)
still open, so the modes of a controller run in parallel on the cluster. The runs are FMU
co-simulations of the Pendubot (the appendix F set, ``parameter_set = 1``), the controller FMU
in the chosen ``configuration`` (its Integer parameter: thesis 0, improved 1; the weights, the
controller model and the online update are then the configuration's defaults: for improved
eq. 4.3, Qi = 80, the sliding mode's redesign, RK4; for thesis the appendix F weights, Euler,
the thesis's sliding-mode design) and the Sine reference, at 1 ms, recorded every 1 ms. Every
run is kept in ``results/sweeps/tracking_range/<FMU>-<configuration>-speed<gamma>/`` under its
run key, so an interrupted study resumes where it stopped.

Run: ``python reports/tracking_range_sweep.py [--configuration thesis|improved]
[--controllers sdre integral smc] [--modes online algebraic lqr preview] [--online-speed 1]
[--workers 2] [--tol 0.01]``.
"""
from __future__ import annotations

from cosim.blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy loads

import argparse  # noqa: E402
import math  # noqa: E402
from pathlib import Path  # noqa: E402

from cosim import sweep  # noqa: E402
from cosim.sweep_file import from_dict  # noqa: E402
from fmus.models.control.catalog import LAWS  # noqa: E402
from fmus.models.control.configuration import Configuration  # noqa: E402
from fmus.models.control.modes import Mode  # noqa: E402
from tracking_range import AFTER, RELATIVE_RMS, UPRIGHT  # noqa: E402  (reports/, beside this file)

#: One full period of 0.2 rad/s, rounded to the 1 ms base step [s].
PERIOD = round(2 * math.pi / 0.2, 3)
MODES = [m.label for m in Mode]
#: controller -> (its FMU, the modes its law offers in the catalog)
CONTROLLERS = {key: (fmu, tuple(m.label for m in LAWS[law].modes))
               for key, fmu, law in (("sdre", "SdrePendubot", "pendubot_sdre"),
                                     ("integral", "SdreIntegralPendubot", "pendubot_sdre_integral"),
                                     ("smc", "SmcPendubot", "pendubot_sliding_mode"))}

SCENARIO = """
[experiment]
stop_time = @PERIOD@
step = 0.001
algorithm = "gauss-seidel"

[instances.reference]
fmu = "Sine"
parameters = { A = 1.0, omega = 0.2 }

[instances.controller]
fmu = "@FMU@"
parameters = { online_speed = @SPEED@, configuration = @CONFIGURATION@ }

[instances.plant]
fmu = "Pendubot"
parameters = { parameter_set = 1, q1_0 = 1.5607, q2_0 = 0.01, dq1_0 = 0.01, dq2_0 = 0.01 }

[[connections]]
from = "reference.r"
to = "controller.r"
[[connections]]
from = "reference.dr"
to = "controller.dr"
[[connections]]
from = "plant.q1"
to = "controller.q1"
[[connections]]
from = "plant.q2"
to = "controller.q2"
[[connections]]
from = "plant.dq1"
to = "controller.dq1"
[[connections]]
from = "plant.dq2"
to = "controller.dq2"
[[connections]]
from = "controller.tau"
to = "plant.tau"

[record]
interval = 0.001
variables = ["reference.r", "plant.q1", "plant.q2"]
"""


def tracks(row: dict) -> bool:
    """The tracking criterion of the module docstring for one sweep row."""
    return bool(row["ok"]) and row["track"] < RELATIVE_RMS * row["reference.A"]


def round_of(fmu: str, points: list[tuple[str, float]], folder: Path, speed: float,
             workers: int | None, configuration: Configuration = Configuration.IMPROVED
             ) -> dict[tuple[str, float], dict]:
    """Run ``points`` (mode, A) of controller ``fmu`` as one zipped sweep; rows by point."""
    folder.mkdir(parents=True, exist_ok=True)
    scenario_file = folder / "scenario.toml"
    scenario_file.write_text(SCENARIO.replace("@PERIOD@", repr(PERIOD)).replace("@FMU@", fmu)
                             .replace("@SPEED@", repr(float(speed)))
                             .replace("@CONFIGURATION@", str(configuration.value)))
    spec = from_dict({
        "scenario": str(scenario_file), "combine": "zip", "time_limit": 3600.0,
        "factors": {"controller.mode": {"values": [int(Mode.parse(m)) for m, _ in points]},
                    "reference.A": {"values": [a for _, a in points]}},
        "metrics": {"track": {"kind": "rms_error", "signal": "plant.q2", "reference": "reference.r",
                              "after": AFTER},
                    "upright": {"kind": "max_deviation", "signal": ["plant.q1", "plant.q2"],
                                "target": math.pi / 2, "after": AFTER}},
        "criterion": {"upright": {"max": UPRIGHT}},
    }, f"tracking range {fmu}", folder, out=folder)
    return {(Mode(r["controller.mode"]).label, r["reference.A"]): r
            for r in sweep.run(spec, workers=workers, progress=True).to_pylist()}


def tracking_ranges(controllers: list[str], modes: list[str], speed: float, workers: int | None,
                    low: float = 0.05, high: float = 3.0, tol: float = 0.01,
                    out: Path = Path("results/sweeps/tracking_range"),
                    configuration: Configuration = Configuration.IMPROVED
                    ) -> dict[tuple[str, str], tuple[float, dict]]:
    """The range A of every (controller, mode) and the row of its run at that A."""
    pairs = [(c, m) for c in controllers for m in CONTROLLERS[c][1] if m in modes]
    bounds = {p: [low, high] for p in pairs}
    rows: dict[tuple[str, str, float], dict] = {}

    def run(points: list[tuple[str, str, float]]) -> None:
        for c in controllers:
            mine = [(m, a) for cc, m, a in points if cc == c]
            if mine:
                fmu = CONTROLLERS[c][0]
                folder = out / f"{fmu}-{configuration.label}-speed{speed:g}"
                for (m, a), row in round_of(fmu, mine, folder, speed, workers, configuration).items():
                    rows[(c, m, a)] = row

    run([(c, m, a) for c, m in pairs for a in (low, high)])
    result: dict[tuple[str, str], tuple[float, dict]] = {}
    for c, m in pairs:
        if not tracks(rows[(c, m, low)]):
            result[(c, m)] = (0.0, rows[(c, m, low)])
        elif tracks(rows[(c, m, high)]):
            result[(c, m)] = (high, rows[(c, m, high)])
    open_pairs = [p for p in pairs if p not in result]
    while open_pairs:
        mids = {p: 0.5 * sum(bounds[p]) for p in open_pairs}
        run([(c, m, mids[(c, m)]) for c, m in open_pairs])
        for p in open_pairs:
            bounds[p][0 if tracks(rows[(*p, mids[p])]) else 1] = mids[p]
        for p in [p for p in open_pairs if bounds[p][1] - bounds[p][0] <= tol]:
            result[p] = (bounds[p][0], rows[(*p, bounds[p][0])])
        open_pairs = [p for p in open_pairs if p not in result]
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configuration", choices=[c.label for c in Configuration],
                        default=Configuration.IMPROVED.label,
                        help="the controller FMU's configuration (default improved, the project's)")
    parser.add_argument("--controllers", nargs="*", default=list(CONTROLLERS), choices=list(CONTROLLERS))
    parser.add_argument("--modes", nargs="*", default=list(MODES), choices=list(MODES))
    parser.add_argument("--online-speed", type=float, default=1.0,
                        help="online mode's flow speed gamma (1: the thesis's form)")
    parser.add_argument("--workers", type=int, help="local Dask workers (default: the cores)")
    parser.add_argument("--tol", type=float, default=0.01, help="bisection tolerance [rad]")
    args = parser.parse_args()
    configuration = Configuration.parse(args.configuration)
    found = tracking_ranges(args.controllers, args.modes, args.online_speed, args.workers, tol=args.tol,
                            configuration=configuration)
    print("| configuration | controller | mode | range A | at that A: upright deviation | rms error |")
    print("|---|---|---|---|---|---|")
    for (c, m), (a, row) in found.items():
        print(f"| {configuration.label} | {c} | `{m}` | {a:.2f} rad ({math.degrees(a):.0f} deg) | "
              f"{row['upright']:.4f} rad | {row['track']:.4f} rad |", flush=True)


if __name__ == "__main__":
    main()
