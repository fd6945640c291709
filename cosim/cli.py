"""The ``cosim`` command line: build, inspect and validate FMUs; run scenarios."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .blas_threads import prefer_single_threaded_blas

prefer_single_threaded_blas()  # before numpy is first imported

from builders import FMU_DIR as DEFAULT_FMU_DIR
from builders.status_shim import BuildError

from .errors import CosimError, InputError
from .scenario import ALGORITHMS


def _resolve_fmu(name_or_path: str, fmu_dir: Path) -> Path:
    path = Path(name_or_path)
    if path.suffix == ".fmu" or path.exists():
        return path
    built = fmu_dir / f"{name_or_path}.fmu"
    if not built.exists():
        raise InputError(f"{built}: no built FMU named {name_or_path!r}; run `cosim build` "
                            "first or give the path of an .fmu file")
    return built


def _parse_value(text: str) -> float | bool:
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    return float(text)


def _parse_sets(items: list[str]) -> dict[str, float | bool]:
    values = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or not name:
            raise InputError(f"--set {item!r}: expected NAME=VALUE")
        try:
            values[name] = _parse_value(text)
        except ValueError:
            raise InputError(f"--set {item!r}: {text!r} is not a number or true/false") from None
    return values


def cmd_build(args) -> int:
    from builders.build import build_all
    for path in build_all(Path(args.out), args.only or None):
        print(path)
    return 0


def cmd_validate(args) -> int:
    from fmpy.validation import validate_fmu
    path = _resolve_fmu(args.fmu, Path(args.fmu_dir))
    problems = validate_fmu(str(path))
    for problem in problems:
        print(f"{path}: {problem}")
    if not problems:
        print(f"{path}: valid")
    return 1 if problems else 0


def cmd_simulate(args) -> int:
    from .csv_recorder import CsvRecorder
    from .fmu_info import read_fmu
    from .single_fmu import SingleRun, run_with_fmpy

    fmu = read_fmu(_resolve_fmu(args.fmu, Path(args.fmu_dir)))
    if not (args.step > 0 and args.stop_time > 0):
        raise InputError(f"--step {args.step} and --stop-time {args.stop_time}: expected both > 0 s")
    steps = round(args.stop_time / args.step)
    if abs(steps * args.step - args.stop_time) > 1e-9 * args.stop_time:
        raise InputError(f"--stop-time {args.stop_time} is not a whole number of --step {args.step}")
    outputs = tuple(args.outputs.split(",")) if args.outputs else tuple(
        v.name for v in fmu.description.modelVariables if v.causality == "output")
    run = SingleRun(fmu, outputs, args.step, steps, _parse_sets(args.set))
    out = Path(args.out) if args.out else Path("results") / f"{fmu.name}.csv"
    with CsvRecorder(out, ("time", *outputs), ("s", *(fmu.unit(n) for n in outputs))) as rec:
        rows = run_with_fmpy(run, on_row=rec.write)
    print(f"{out}: {len(rows)} rows, t = 0..{rows[-1, 0]:g} s")
    for name, value in zip(outputs, rows[-1, 1:]):
        print(f"  {name} = {value:.6g} {fmu.unit(name)}")
    return 0


def _scenario_path(text: str) -> Path:
    """A scenario file, or the name of one shipped in cosim/scenarios/."""
    path = Path(text)
    if path.suffix or path.exists():
        return path
    return Path(__file__).parent / "scenarios" / f"{text}.toml"


def cmd_run(args) -> int:
    from tqdm import tqdm

    from . import scenario as scenarios
    from .master import run

    path = _scenario_path(args.scenario)
    if path.suffix.lower() in (".ssp", ".ssd"):
        from .ssp import import_ssp
        loaded = import_ssp(path)
    else:
        loaded = scenarios.load(path, Path(args.fmu_dir))
    s = loaded.with_overrides(args.stop_time, args.step, args.algorithm, _parse_sets(args.set))
    out = Path(args.out) if args.out else Path("results") / path.stem
    total = round((s.stop_time - s.start_time) / s.step)
    with tqdm(total=total, delay=1.0, unit="step", file=sys.stderr, leave=False) as bar:
        result = run(s, out, progress=lambda done, _: bar.update(done - bar.n))
    wall = result.metadata["wall_time_s"]
    print(f"{out}/results.csv: {len(result.data)} rows, t = {s.start_time:g}..{s.stop_time:g} s, "
          f"{s.algorithm}, {wall:.2f} s wall ({(s.stop_time - s.start_time) / wall:.1f}x real time)")
    return 0


def cmd_info(args) -> int:
    from .fmu_archive import check_archive
    from .fmu_info import read_fmu

    path = _resolve_fmu(args.fmu, Path(args.fmu_dir))
    check_archive(path)
    info = read_fmu(path)
    md = info.description
    print(f"{path}: {md.modelName} (FMI {md.fmiVersion} co-simulation, {md.generationTool})")
    if md.description:
        print(f"  {md.description}")
    for v in md.modelVariables:
        unit = f" [{v.unit}]" if v.unit else ""
        start = f" = {v.start}" if v.start is not None else ""
        print(f"  {v.causality:<10} {v.type:<8} {v.name}{unit}{start}  {v.description or ''}")
    return 0


def cmd_export_ssp(args) -> int:
    from . import scenario as scenarios
    from .ssp import export_ssp

    path = _scenario_path(args.scenario)
    s = scenarios.load(path, Path(args.fmu_dir))
    out = Path(args.out) if args.out else Path("results") / f"{path.stem}.ssp"
    print(export_ssp(s, out))
    return 0


def _fmu_dir_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("--fmu-dir", default=str(DEFAULT_FMU_DIR),
                   help="where FMUs named without a path are (default %(default)s)")


def _fmu_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("fmu", help="an .fmu path or the name of one of our built FMUs")
    _fmu_dir_argument(p)


def _scenario_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help="a scenario file, or the name of one in cosim/scenarios/")


def _set_argument(p: argparse.ArgumentParser, metavar: str) -> None:
    p.add_argument("--set", action="append", default=[], metavar=metavar,
                   help="start value of a parameter or input (repeatable)")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="cosim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("build", help="build every FMU into build/fmus/<Name>.fmu")
    p.add_argument("--out", default=str(DEFAULT_FMU_DIR), help="output folder (default %(default)s)")
    p.add_argument("--only", nargs="*", help="build only these FMUs")
    p.set_defaults(func=cmd_build)

    p = sub.add_parser("validate", help="check an FMU with FMPy's validation")
    _fmu_arguments(p)
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("run", help="run a co-simulation scenario (TOML or .ssp/.ssd)")
    _scenario_argument(p)
    p.add_argument("--stop-time", type=float, help="override the scenario's stop time [s]")
    p.add_argument("--step", type=float, help="override the base communication step [s]")
    p.add_argument("--algorithm", choices=ALGORITHMS)
    p.add_argument("--out", help="result folder (default results/<scenario>)")
    _set_argument(p, "INSTANCE.NAME=VALUE")
    _fmu_dir_argument(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("info", help="print an FMU's variables")
    _fmu_arguments(p)
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("export-ssp", help="export a scenario with its FMUs to an SSP 1.0 file")
    _scenario_argument(p)
    p.add_argument("--out", help="the .ssp file (default results/<scenario>.ssp)")
    _fmu_dir_argument(p)
    p.set_defaults(func=cmd_export_ssp)

    p = sub.add_parser("simulate", help="run one FMU on its own and record its outputs to CSV")
    _fmu_arguments(p)
    p.add_argument("--stop-time", type=float, default=5.0, help="[s] (default %(default)s)")
    p.add_argument("--step", type=float, default=1e-3, help="communication step [s] (default %(default)s)")
    _set_argument(p, "NAME=VALUE")
    p.add_argument("--outputs", help="comma-separated outputs to record (default: all)")
    p.add_argument("--out", help="CSV file (default results/<Name>.csv)")
    p.set_defaults(func=cmd_simulate)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    try:
        return args.func(args)
    except InputError as err:
        print(f"cosim: error: {err}", file=sys.stderr)
        return 2
    except (CosimError, BuildError) as err:  # a run or a build failed: the message names it
        print(f"cosim: error: {err}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
