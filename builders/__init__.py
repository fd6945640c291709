"""Turn the slave classes of :mod:`fmus.slaves` into valid FMI 2.0 co-simulation FMUs."""

from pathlib import Path

#: Where ``cosim build`` writes the FMUs, and where scenarios find FMUs named without a path.
FMU_DIR = Path("build") / "fmus"
#: The only platform our FMUs ship a binary for (the status adapter is compiled here).
PLATFORM = "linux64"
