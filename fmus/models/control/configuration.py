"""Which design a controller follows: the thesis's, or the project's own.

The controller FMUs' Integer parameter ``configuration`` takes the values of
:class:`Configuration`; every range, error and cost figure in the README and the reports names
the configuration it belongs to.
"""
from __future__ import annotations

from .labelled import LabelledEnum


class Configuration(LabelledEnum):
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
