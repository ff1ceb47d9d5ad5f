"""The post-peak stop rule of the UCS and Brazilian templates."""

import pytest

from dfem.labtests.base import post_peak_stop


def _rows(loads, cracks):
    return [{"load": p, "cracks_tension": c, "cracks_shear": 0}
            for p, c in zip(loads, cracks, strict=True)]


def test_post_peak_stop_waits_for_a_failed_flaw():
    """after_failure (the Brazilian): a fall below the fraction of the peak stops the run
    once a flaw has failed; the same fall before any failure (a platen seating on a disc's
    outline) does not."""
    stop = post_peak_stop("load", 0.9, after_failure=True)
    assert not stop(_rows([0.0, 10.0, 5.0], [0, 0, 0]))  # elastic ripple: goes on
    assert stop(_rows([0.0, 10.0, 5.0], [0, 0, 1]))  # the same after a failure: stops
    assert not stop(_rows([0.0, 10.0, 9.5], [0, 1, 2]))  # within 10 % of the peak
    assert not stop(_rows([0.0, 10.0, 12.0], [0, 1, 2]))  # still rising


@pytest.mark.parametrize("cracks", [0, 1])
def test_post_peak_stop_of_the_ucs_does_not_wait(cracks):
    """Without after_failure (the UCS) the fall alone stops the run, failed flaws or not
    (a specimen whose peak is a joint sliding has none)."""
    stop = post_peak_stop("load", 0.7)
    assert stop(_rows([0.0, 10.0, 6.0], [0, cracks, cracks]))
    assert not stop(_rows([0.0, 10.0, 7.5], [0, cracks, cracks]))
