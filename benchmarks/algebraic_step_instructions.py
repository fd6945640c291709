"""Instructions per algebraic-mode step of the Pendubot SDRE law (FMI-free), counted by callgrind.

Instruction counts do not depend on the machine's load, so two source trees (this checkout and
an older one, say) can be compared on a busy machine:

    python benchmarks/algebraic_step_instructions.py --tree . --tree ../old-checkout

For each tree it runs the law for 1 and for 1 + N steps under ``valgrind --tool=callgrind``
(``PYTHONHASHSEED=0``, single-threaded BLAS) and prints (count(1 + N) - count(1)) / N.
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

STEPS = """
import sys
import numpy as np
from fmus.models.control.catalog import LAWS
law = LAWS["pendubot_sdre"].build("algebraic")
x0 = np.array([np.pi / 2, 0.0, 0.0, 0.0])
for k in range(int(sys.argv[1])):
    x = x0 + 0.2 * np.array([np.sin(0.01 * k), np.cos(0.013 * k) - 1, 0.1 * np.sin(0.02 * k), 0.0])
    law.advance(law.evaluate(x, x0 + np.array([0.0, 0.1 * np.sin(0.001 * k), 0.0, 0.0]),
                             np.zeros(4)), 1e-3)
"""


def instructions(tree: Path, steps: int, work: Path) -> int:
    """callgrind's total instruction count of ``steps`` law steps with ``tree`` on the path."""
    script = work / "steps.py"
    script.write_text(STEPS)
    env = {**os.environ, "PYTHONPATH": str(tree), "PYTHONHASHSEED": "0",
           "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    done = subprocess.run(["valgrind", "--tool=callgrind", f"--callgrind-out-file={work / 'cg.out'}",
                           sys.executable, str(script), str(steps)],
                          env=env, capture_output=True, text=True, check=True)
    return int(re.search(r"Collected : (\d+)", done.stderr)[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", action="append", type=Path, help="a source tree (default: this checkout)")
    parser.add_argument("--steps", type=int, default=200)
    args = parser.parse_args()
    trees = args.tree or [Path(__file__).resolve().parents[1]]
    with tempfile.TemporaryDirectory() as tmp:
        for tree in trees:
            one = instructions(tree.resolve(), 1, Path(tmp))
            many = instructions(tree.resolve(), 1 + args.steps, Path(tmp))
            print(f"{tree}: {(many - one) / args.steps:.0f} instructions per algebraic step")


if __name__ == "__main__":
    main()
