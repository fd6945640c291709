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


def rms_error(reference: np.ndarray, output: np.ndarray) -> float:
    """The rms of reference - output (their unit).

    Raises
    ------
    ValueError
        If the window is empty.
    """
    error = np.asarray(reference) - np.asarray(output)
    if error.size == 0:
        raise ValueError("rms of the tracking error over an empty window")
    return float(np.sqrt(np.mean(error ** 2)))


def upright_deviation(q1: np.ndarray, q2: np.ndarray) -> float:
    """The Pendubot's largest |q1 + q2 - pi/2| [rad]: link 2's angle from upright.

    Raises
    ------
    ValueError
        If the window is empty.
    """
    angle = np.asarray(q1) + np.asarray(q2) - math.pi / 2
    if angle.size == 0:
        raise ValueError("upright deviation over an empty window")
    return float(np.max(np.abs(angle)))


def max_error(reference: np.ndarray, output: np.ndarray) -> float:
    """The largest |reference - output| (their unit).

    Raises
    ------
    ValueError
        If the window is empty.
    """
    error = np.asarray(reference) - np.asarray(output)
    if error.size == 0:
        raise ValueError("largest tracking error over an empty window")
    return float(np.max(np.abs(error)))
