"""The bounds on what one input file may make the program do, and how each is set.

Every limit is a whole number of at least its minimum (1; 0 for the FMU log's keep counts)
with a default, set by a keyword argument where the caller offers one, else by its
environment variable. The limits, where they are applied and their
defaults (the figures behind them: reports/benchmarks.md and the modules named):

============================  ==================================================  =========
environment variable          what it bounds                                      default
============================  ==================================================  =========
COSIM_MAX_EXTRACT_BYTES       uncompressed bytes of one archive (safe_zip)        1 GiB
COSIM_MAX_EXTRACT_ENTRIES     entries of one archive, implied folders included    10000
                              (and its central directory: 1 KiB per entry)
COSIM_MAX_EXTRACT_DEPTH       folder levels of one archive entry's path           64
COSIM_MAX_XML_BYTES           bytes of one XML file (safe_xml)                    64 MiB
COSIM_MAX_XML_ELEMENTS        elements of one XML file                            1000000
COSIM_MAX_XML_DEPTH           element nesting depth of one XML file               256
COSIM_MAX_SWEEP_RUNS          runs of one sweep design (sweep_design)             1000000
COSIM_MAX_INPUT_BYTES         bytes of one TOML or JSON file (safe_input)         16 MiB
COSIM_MAX_INPUT_DEPTH         nesting levels of one TOML or JSON file             64
COSIM_MAX_INPUT_ITEMS         keys, values and tables of one TOML or JSON file    100000
COSIM_LOG_KEEP_FIRST          first FMU log messages kept per instance (>= 0;     100
                              fmu_logging)
COSIM_LOG_KEEP_LAST           last FMU log messages kept per instance (>= 0)      100
============================  ==================================================  =========
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from .errors import InputError


@dataclass(frozen=True)
class Limit:
    """One bound: its environment variable, its default, the least value it takes and how
    messages name it."""

    env: str
    default: int
    minimum: int = 1
    what: str = "limit"

    def value(self, given: int | None = None) -> int:
        """``given``, else the environment variable's value, else the default.

        Raises
        ------
        InputError
            ``given`` or the environment variable is not a whole number >= ``minimum``; the
            message names the variable and the value.
        """
        expected = "> 0" if self.minimum == 1 else f">= {self.minimum}"
        source = "argument"
        if given is None:
            text = os.environ.get(self.env)
            if text is None:
                return self.default
            source = f"environment variable {self.env}"
            try:
                given = int(text.strip())
            except ValueError:
                raise InputError(f"{source} = {text!r}: expected a whole number {expected}") from None
        if isinstance(given, bool) or not isinstance(given, int) or given < self.minimum:
            raise InputError(f"{self.what} ({source}, {self.env}) = {given!r}: expected a whole "
                             f"number {expected}")
        return given


EXTRACT_BYTES = Limit("COSIM_MAX_EXTRACT_BYTES", 1 << 30)
EXTRACT_ENTRIES = Limit("COSIM_MAX_EXTRACT_ENTRIES", 10_000)
EXTRACT_DEPTH = Limit("COSIM_MAX_EXTRACT_DEPTH", 64)
XML_BYTES = Limit("COSIM_MAX_XML_BYTES", 64 << 20)
XML_ELEMENTS = Limit("COSIM_MAX_XML_ELEMENTS", 1_000_000)
XML_DEPTH = Limit("COSIM_MAX_XML_DEPTH", 256)
SWEEP_RUNS = Limit("COSIM_MAX_SWEEP_RUNS", 1_000_000)
INPUT_BYTES = Limit("COSIM_MAX_INPUT_BYTES", 16 << 20)
INPUT_DEPTH = Limit("COSIM_MAX_INPUT_DEPTH", 64)
INPUT_ITEMS = Limit("COSIM_MAX_INPUT_ITEMS", 100_000)
