"""The peak definition (dfem.labtests.peak): a lasting post-peak drop or a residual plateau
confirms a peak; a curve with neither has none; the stop rule and the full reading agree."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dfem.labtests.peak import confirmed, first_peak, read_peak

MM = 1e-3
X = np.linspace(0.0, 6 * MM, 601)  # a row every 0.01 mm, as a direct shear history


def _brittle(x, peak_at=1.5 * MM, peak=2.0, residual=1.2):
    """Linear rise to ``peak`` at ``peak_at``, a fall to ``residual`` over 0.5 mm, flat."""
    y = np.where(x <= peak_at, peak * x / peak_at, 0.0)
    fall = (x > peak_at) & (x <= peak_at + 0.5 * MM)
    y[fall] = peak - (peak - residual) * (x[fall] - peak_at) / (0.5 * MM)
    y[x > peak_at + 0.5 * MM] = residual
    return y


def test_a_drop_confirms_the_peak_before_it():
    y = _brittle(X)
    r = read_peak(X, y, 0.95)
    assert r.reached and r.by == "drop"
    assert X[r.index] == pytest.approx(1.5 * MM) and r.value == pytest.approx(2.0)
    # confirmed once the curve has stayed below 95 % of 2.0 for 0.1 mm: it falls 1.6 MPa per
    # mm, so it crosses 1.9 at 1.5625 mm and the window of 0.1 mm ends 0.1 mm later
    assert X[r.confirmed_index] == pytest.approx(1.5625 * MM + 0.1 * MM, abs=0.011 * MM)
    assert r.first_index == r.index  # the only maximum is also the first peak


def test_a_hardening_curve_has_no_peak():
    y = 1.0 + 0.5 * X / MM  # rising 25 % over the last mm: not a plateau
    r = read_peak(X, y, 0.95)
    assert not r.reached and r.by is None and r.confirmed_index is None
    assert r.index == len(X) - 1  # its maximum is only where the run stopped
    assert r.first_index is None


def test_a_plateau_confirms_a_frictional_peak():
    """Elastic rise, then a flat line within 1 % (a persistent frictional joint): the
    plateau confirms the peak 1 mm after the curve reached it."""
    y = np.minimum(X / (0.3 * MM), 1.0) * (1.0 + 0.005 * np.sin(X / (0.05 * MM)))
    r = read_peak(X, y, 0.95)
    assert r.reached and r.by == "plateau"
    lo, hi = r.plateau
    assert X[hi] - X[lo] == pytest.approx(1.0 * MM, abs=0.011 * MM)
    # the plateau starts where the rise is within 2 % of its top, 1 mm before it confirms
    assert X[r.confirmed_index] == pytest.approx(0.3 * MM * 0.98 + 1.0 * MM, abs=0.03 * MM)


def test_ripple_at_the_start_and_a_short_dip_are_not_peaks():
    """A 10 % dip lasting 0.05 mm (one contact breaking) and a wobble of the elastic start
    confirm nothing: the fall must last 0.1 mm."""
    y = 0.5 * X / MM
    y[2] = 0.5 * y[1]  # a start ripple: below 95 % of the earlier maximum, for one row
    dip = (X > 2.0 * MM) & (X < 2.05 * MM)
    y[dip] *= 0.9
    r = read_peak(X, y, 0.95)
    assert not r.reached
    assert first_peak(X, y) is None


def test_first_peak_is_the_bridge_before_a_higher_peak():
    """A 3 % fall at 1 mm (a bridge failing, less than the 5 % that confirms a peak), then
    a climb to a higher maximum that falls by 20 %: the first peak is the bridge, the peak
    the higher one."""
    y = np.interp(X, [0, 1 * MM, 1.3 * MM, 3 * MM, 3.5 * MM, 6 * MM],
                  [0, 1.0, 0.97, 1.4, 1.1, 1.1])
    r = read_peak(X, y, 0.95)
    assert r.by == "drop" and X[r.index] == pytest.approx(3 * MM)
    assert X[r.first_index] == pytest.approx(1 * MM)


@settings(max_examples=60, deadline=None)
@given(peak_at=st.floats(0.5, 3.0), peak=st.floats(0.1e6, 10e6),
       residual=st.floats(0.2, 0.9), noise=st.floats(0.0, 0.005), seed=st.integers(0, 99))
def test_the_stop_rule_stops_where_the_reading_confirms(peak_at, peak, residual, noise, seed):
    """Row by row, :func:`confirmed` first fires at the reading's ``confirmed_index`` (the
    run stops where the result says the peak was confirmed), for any brittle curve and
    stress scale, with up to 0.5 % of noise: the peak is then within the noise of the
    curve's true peak, found at its displacement within 0.05 mm."""
    rng = np.random.default_rng(seed)
    y = _brittle(X, peak_at * MM, peak, residual * peak)
    y = y * (1.0 + noise * rng.standard_normal(len(X)))
    r = read_peak(X, y, 0.95)
    first = next(j for j in range(len(X)) if confirmed(X, y, j, 0.95) is not None)
    assert r.confirmed_index == first
    # 3 sigma of the noise, and the rows' spacing: 0.01 mm on a rise of peak_at mm
    assert r.value == pytest.approx(peak, rel=3 * noise + 0.01 / peak_at)
    # the maximum of a noisy top lies where the curve is within 3 sigma of the peak: on
    # the rise, peak / peak_at per mm, that is 3 noise peak_at mm before it; or on the fall
    slope_room = 3 * noise * peak_at * MM + 0.01 * MM
    assert abs(X[r.index] - peak_at * MM) <= max(slope_room, 0.05 * MM)


def test_plateau_length_and_drop_are_the_callers():
    """A 4 % fall does not confirm at 0.95, it does at 0.97; a shorter plateau length
    confirms a plateau sooner."""
    y = _brittle(X, residual=1.92)  # a 4 % fall
    assert read_peak(X, y, 0.95).by == "plateau"  # the flat residual, 1 mm on
    assert read_peak(X, y, 0.97).by == "drop"
    flat = np.minimum(X / (0.3 * MM), 1.0)
    long_ = read_peak(X, flat, 0.95, plateau_length=1.0 * MM).confirmed_index
    short = read_peak(X, flat, 0.95, plateau_length=0.5 * MM).confirmed_index
    assert short < long_
    assert math.isclose(X[long_] - X[short], 0.5 * MM, abs_tol=0.011 * MM)


def test_dfem_run_says_when_a_direct_shear_run_has_no_peak():
    """The one-screen summary names a run without a confirmed peak, and says how a peak
    was confirmed otherwise."""
    from dfem.labtests.run import summary_text

    res = {"test": "direct_shear", "blocks": 1, "zones": 1, "contacts": 1, "cycles": 1,
           "time_step": 1e-7, "wall_time_s": 1.0, "setup_time_s": 0.1,
           "normal_stress": 1e6, "peak_shear_stress": 1.5e6,
           "shear_displacement_at_peak": 2e-3, "residual_shear_stress": 1.5e6,
           "dilation_at_peak": 3e-4, "peak_reached": False, "peak_confirmed_by": None,
           "shear_displacement_at_confirmation": None, "first_peak_shear_stress": None,
           "max_shear_displacement": 2e-3, "loading_velocity": 0.04}
    assert "NO PEAK" in summary_text(res) and "2 mm" in summary_text(res)
    res.update(peak_reached=True, peak_confirmed_by="plateau",
               shear_displacement_at_confirmation=1.5e-3,
               first_peak_shear_stress=1.2e6, shear_displacement_at_first_peak=0.8e-3)
    text = summary_text(res)
    assert "NO PEAK" not in text and "residual plateau at 1.5 mm" in text
    assert "first peak" in text and "0.8 mm" in text
