"""The metrics library on record arrays whose values are worked out by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

from cosim.errors import InputError
from cosim.metrics import Bound, parse, parse_bound, passes


def record(**columns) -> np.ndarray:
    names = ["time"] + [k for k in columns if k != "time"]
    dtype = [(n.replace("__", "."), float) for n in names]
    out = np.zeros(len(columns["time"]), dtype=dtype)
    for n in names:
        out[n.replace("__", ".")] = columns[n]
    return out


DATA = record(time=[0.0, 1.0, 2.0, 3.0], p__x=[3.0, 1.0, -2.0, 0.5], p__y=[0.0, 1.0, 1.0, 0.0],
              r__r=[1.0, 1.0, 1.0, 1.0])


def metric(**spec):
    return parse("m", spec, "test.toml")


def test_rms_error_after_the_transient():
    # samples t > 1: errors r - x = 3, 0.5
    m = metric(kind="rms_error", signal="p.x", reference="r.r", after=1.0)
    assert m(DATA) == pytest.approx(math.sqrt((9 + 0.25) / 2))


def test_max_error_against_a_number():
    m = metric(kind="max_error", signal="p.x", reference=1.0)
    assert m(DATA) == pytest.approx(3.0)


def test_a_list_of_signals_is_their_sum():
    # x + y = 3, 2, -1, 0.5; deviation from 0.5: 2.5, 1.5, 1.5, 0
    m = metric(kind="max_deviation", signal=["p.x", "p.y"], target=0.5)
    assert m(DATA) == pytest.approx(2.5)


def test_peak_rms_and_final():
    assert metric(kind="peak", signal="p.x")(DATA) == pytest.approx(3.0)
    assert metric(kind="rms", signal="p.y", after=1.0)(DATA) == pytest.approx(math.sqrt(0.5))  # t > 1: 1, 0
    assert metric(kind="final", signal="p.x")(DATA) == pytest.approx(0.5)


def test_settling_time():
    # |x - 0| <= 1: outside at t=0 and t=2, inside from t=3 on
    assert metric(kind="settling_time", signal="p.x", band=1.0)(DATA) == 3.0
    # |y - 1| <= 1.5: inside everywhere, settled at the first sample
    assert metric(kind="settling_time", signal="p.y", target=1.0, band=1.5)(DATA) == 0.0
    # outside the band at the end: never settled
    assert metric(kind="settling_time", signal="p.x", target=-2.0, band=0.1)(DATA) == math.inf


def test_an_empty_window_is_nan_and_never_passes():
    value = metric(kind="rms", signal="p.x", after=10.0)(DATA)
    assert math.isnan(value)
    assert not passes({"m": value}, ())
    assert not passes({"m": math.inf}, (Bound("m", None, None),))
    assert passes({"m": 0.1}, (Bound("m", None, 0.2),))
    assert not passes({"m": 0.3}, (Bound("m", None, 0.2),))
    assert not passes({"m": 0.1}, (Bound("m", 0.15, None),))


@pytest.mark.parametrize("spec, message", [
    ({"kind": "rms_eror", "signal": "p.x"}, "kind = 'rms_eror': expected one of .*did you mean 'rms_error'"),
    ({"kind": "rms_error", "signal": "p.x"}, "kind rms_error needs 'reference'"),
    ({"kind": "peak", "signal": "px"}, r"signal = 'px': expected 'instance.variable'"),
    ({"kind": "peak", "signal": "p.x", "band": 1.0}, "unknown key 'band' for kind peak"),
    ({"kind": "settling_time", "signal": "p.x", "band": 0.0}, r"band = 0.0: expected a finite number > 0"),
    ({"kind": "rms", "signal": "p.x", "after": float("nan")}, "after = nan: expected a finite number"),
])
def test_bad_metric_tables(spec, message):
    with pytest.raises(InputError, match=f"test.toml: metric m: {message}"):
        metric(**spec)


def test_bad_bounds():
    with pytest.raises(InputError, match="criterion m: min = 2.0 exceeds max = 1.0"):
        parse_bound("m", {"min": 2.0, "max": 1.0}, "test.toml")
    with pytest.raises(InputError, match=r"criterion m = \{'below': 1\}: expected \{ min"):
        parse_bound("m", {"below": 1}, "test.toml")
