"""Parameters of the first-order lag T y' = u - y (:func:`fmus.models.blocks.first_order_lag_step`)."""
from __future__ import annotations

from .params import Param, table
from .validation import FINITE, POSITIVE

PARAMETERS: dict[str, Param] = table(
    Param("T", 0.02, "s", POSITIVE, "time constant"),
    Param("y0", 0.0, "N.m", FINITE, "initial output"),
)
