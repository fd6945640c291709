"""Which design a controller follows: the thesis's, or the project's own.

The controller FMUs' Integer parameter ``configuration`` takes the values of
:class:`Configuration`; every range, error and cost figure in the README and the reports names
the configuration it belongs to.
"""
from __future__ import annotations

from enum import IntEnum


class Configuration(IntEnum):
    """The set of design choices a controller is built with.

    THESIS
        Everything the thesis's design fixes, as the thesis (its appendix F code where the text
        and the code differ, with the errata fixed) did it: its SDC factorizations (eq. 2.42
        with the corrected alpha, eq. 2.49 / F.3), its code's weights, its model constants, its
        explicit-Euler update of P and z, its sliding-mode design.
    IMPROVED
        The project's own choices (its factorizations, weights, RK4 update and sliding-mode
        redesign; see reports/).
    """

    THESIS = 0
    IMPROVED = 1

    @property
    def label(self) -> str:
        """The configuration's name in lower case, as the FMUs and the reports print it."""
        return self.name.lower()

    @classmethod
    def parse(cls, value: int | str) -> Configuration:
        """The configuration named by an integer (0, 1) or a label (``"thesis"``, ``"improved"``).

        Raises
        ------
        ValueError
            If ``value`` names no configuration; the message lists them.
        """
        if isinstance(value, str):
            for configuration in cls:
                if configuration.label == value:
                    return configuration
        elif isinstance(value, int) and not isinstance(value, bool) and value in cls._value2member_map_:
            return cls(value)
        choices = ", ".join(f"{c.value} ({c.label})" for c in cls)
        raise ValueError(f"configuration {value!r}: expected one of {choices}")
