"""Tracking metrics of recorded signals, one definition for the reports, the tests and sweeps.

The signals are arrays sampled at the same times (a recorder's columns, or the rows of a
plain loop); the metrics are taken over a window of them, usually :func:`after` a transient.
"""
from __future__ import annotations

import math

import numpy as np


def after(t: np.ndarray, t0: float) -> np.ndarray:
    """The samples with time t > t0 [s] (a boolean mask)."""
    return np.asarray(t) > t0


def rms(values: np.ndarray) -> float:
    """sqrt(mean(values^2)) (their unit).

    Raises
    ------
    ValueError
        If there are no values (an empty window).
    """
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ValueError("rms over an empty window")
    return float(np.sqrt(np.mean(values ** 2)))


def max_abs(values: np.ndarray) -> float:
    """max(|values|) (their unit).

    Raises
    ------
    ValueError
        If there are no values (an empty window).
    """
    values = np.asarray(values, dtype=float)
    if values.size == 0:
        raise ValueError("largest value over an empty window")
    return float(np.max(np.abs(values)))


def rms_error(reference: np.ndarray, output: np.ndarray) -> float:
    """The rms of reference - output (their unit); ValueError for an empty window."""
    return rms(np.asarray(reference) - np.asarray(output))


def upright_deviation(q1: np.ndarray, q2: np.ndarray) -> float:
    """The Pendubot's largest |q1 + q2 - pi/2| [rad]: link 2's angle from upright;
    ValueError for an empty window."""
    return max_abs(np.asarray(q1) + np.asarray(q2) - math.pi / 2)


def max_error(reference: np.ndarray, output: np.ndarray) -> float:
    """The largest |reference - output| (their unit); ValueError for an empty window."""
    return max_abs(np.asarray(reference) - np.asarray(output))
