"""The peak of a loading curve, read one way for every test (ISRM-style).

A curve ``y`` (stress) against a monotone loading coordinate ``x`` (displacement or strain)
has a **peak** when the test's own history confirms it, by either of:

- a **post-peak drop**: the curve has stayed below ``drop_fraction`` x its earlier maximum
  (the direct shear default 0.95: a fall of 5 %) over the last ``confirm_length`` of ``x``
  (a tenth of the plateau length by default): a fall that lasts, not the ripple of the
  elastic start or of one breaking contact; the peak is that earlier maximum;
- a **residual plateau**: over the last ``plateau_length`` of ``x`` the curve stays within
  ``plateau_tolerance`` of its own maximum there (at the peak, as a frictional joint
  slides, or below it after a smaller fall); the peak is the maximum up to that row, the
  plateau's mean its residual.

A curve with neither has **no peak**: its maximum is only the value at which the run was
told to stop (``peak_reached`` false), and no report may pass it off as a strength.

The **first peak** is the first local maximum that the curve then stays more than
``plateau_tolerance`` below (more than the band the plateau rule calls flat) over
``confirm_length`` before it rises above it again: the failure of a rock bridge, the point
Lajtai read off his curves. It is at or before the peak.

:func:`confirmed` tests one row (a stop rule calls it on the newest row, so a run stops at
the row at which its peak is confirmed) and :func:`read_peak` scans a whole curve with the
same test, so the two agree on where the peak was confirmed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: the residual plateau: within 2 % of its maximum ...
PLATEAU_TOLERANCE = 0.02
#: ... over at least this much loading displacement [m] (direct shear; 1 mm is about a
#: seventh of the example's block size, ten times the length a fall must last)
PLATEAU_LENGTH = 1.0e-3
#: a fall confirms a peak once it has lasted this fraction of the plateau length (0.1 mm
#: in direct shear). Without it the elastic start's ripple confirmed a "peak": on the
#: example the second history row (0.002 mm of shear, 9 kPa) stands above the third
CONFIRM_FRACTION = 0.1


#: ``test.stop_post_peak`` when the scene leaves it unset, by test kind: a 5 % fall
#: confirms a direct shear peak (ISRM-style; brittle plaster falls by more
#: once its bridge fails); compression tests run on to 70 % of the peak, far enough down
#: the post-peak branch to show the failure, as UCS calibrations report it
DEFAULT_STOP_POST_PEAK = {"direct_shear": 0.95, "ucs": 0.7, "biaxial": 0.7, "brazilian": 0.7}


def stop_fraction(test) -> float:
    """``test.stop_post_peak`` of a scene's ``test`` section, or its kind's default."""
    v = test.stop_post_peak
    return DEFAULT_STOP_POST_PEAK.get(test.kind, 0.7) if v is None else float(v)


@dataclass(frozen=True)
class PeakReading:
    """What :func:`read_peak` read off a curve (row indices into the curve)."""

    index: int  #: row of the peak (of the maximum when there is no peak)
    value: float  #: the peak (the maximum when there is no peak)
    reached: bool  #: whether a drop or a plateau confirmed it
    by: str | None  #: "drop", "plateau" or None
    confirmed_index: int | None  #: the row that confirmed it
    first_index: int | None  #: the first local maximum followed by a fall, or None
    plateau: tuple[int, int] | None  #: first and last row of the residual plateau


def _window_start(x, j: int, length: float) -> int | None:
    """The first row of the window of ``x`` that ends at row ``j`` and spans ``length``;
    None while the curve is shorter than that."""
    if x[j] - x[0] < length:
        return None
    return int(np.searchsorted(x, x[j] - length, side="left"))


def confirmed(x, y, j: int, drop_fraction: float, *,
              plateau_tolerance: float = PLATEAU_TOLERANCE,
              plateau_length: float = PLATEAU_LENGTH,
              confirm_length: float | None = None) -> str | None:
    """Whether row ``j`` of the curve confirms a peak: "drop", "plateau" or None."""
    cl = CONFIRM_FRACTION * plateau_length if confirm_length is None else confirm_length
    i0 = _window_start(x, j, cl)
    if i0 is not None and i0 > 0:
        before = float(np.max(y[:i0]))
        if before > 0.0 and float(np.max(y[i0: j + 1])) < drop_fraction * before:
            return "drop"
    i0 = _window_start(x, j, plateau_length) if plateau_length > 0.0 else None
    if i0 is not None and j - i0 >= 2:
        w = y[i0: j + 1]
        top = float(np.max(w))
        if top > 0.0 and top - float(np.min(w)) <= plateau_tolerance * top:
            return "plateau"
    return None


def read_peak(x, y, drop_fraction: float, *, plateau_tolerance: float = PLATEAU_TOLERANCE,
              plateau_length: float = PLATEAU_LENGTH,
              confirm_length: float | None = None) -> PeakReading:
    """Read the peak of the curve ``y(x)`` by the rules of this module."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    cl = CONFIRM_FRACTION * plateau_length if confirm_length is None else confirm_length
    if len(y) == 0:
        return PeakReading(0, float("nan"), False, None, None, None, None)
    by, jc = None, None
    for j in range(len(y)):
        by = confirmed(x, y, j, drop_fraction, plateau_tolerance=plateau_tolerance,
                       plateau_length=plateau_length, confirm_length=cl)
        if by is not None:
            jc = j
            break
    if by == "drop":
        end = _window_start(x, jc, cl)  # the maximum before the fall
    else:
        end = len(y) if jc is None else jc + 1
    ip = int(np.argmax(y[:end]))
    plateau = None
    if by == "plateau":
        plateau = (_window_start(x, jc, plateau_length), int(jc))
    return PeakReading(
        index=ip,
        value=float(y[ip]),
        reached=by is not None,
        by=by,
        confirmed_index=jc,
        first_index=first_peak(x, y, plateau_tolerance, cl),
        plateau=plateau,
    )


def first_peak(x, y, fall: float = PLATEAU_TOLERANCE,
               confirm_length: float = CONFIRM_FRACTION * PLATEAU_LENGTH) -> int | None:
    """The first row at which the curve stands at its maximum so far and from which it then
    stays below ``1 - fall`` of it over ``confirm_length`` of ``x`` before rising above it
    again; None if it never does."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    i = 0  # the row of the current running maximum
    below = None  # the first row of the current stretch below (1 - fall) x y[i]
    for j in range(1, len(y)):
        if y[j] > y[i]:
            i, below = j, None
        elif y[i] > 0.0 and y[j] < (1.0 - fall) * y[i]:
            if below is None:
                below = j
            if x[j] - x[below] >= confirm_length:
                return i
        else:
            below = None
    return None
