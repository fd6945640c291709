"""The master records the wall time each instance spends in fmi2DoStep (run.json step_timing)."""
from __future__ import annotations

import json
import math
from pathlib import Path

from cosim import master, scenario

SHORT = Path(__file__).parent / "report_sections" / "short_loop.toml"


def test_step_timing_per_instance_is_positive_finite_counted_and_within_the_wall_time(fmu_dir, tmp_path):
    loaded = scenario.load(SHORT, fmu_dir)
    result = master.run(loaded, tmp_path / "run")
    timing = json.loads((tmp_path / "run" / "run.json").read_text())["step_timing"]
    assert timing == result.metadata["step_timing"]
    # 2 s at a 1 ms base step: the reference steps every 10 ms, the others every base step
    assert {name: t["steps"] for name, t in timing.items()} == {
        "reference": 200, "controller": 2000, "motor": 2000, "plant": 2000}
    for name, t in timing.items():
        assert math.isfinite(t["do_step_s"]) and t["do_step_s"] > 0, name
    assert sum(t["do_step_s"] for t in timing.values()) < result.metadata["wall_time_s"]

