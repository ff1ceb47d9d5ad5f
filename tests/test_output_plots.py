"""matplotlib run plots: they plot what they are given, in the units they say."""

from __future__ import annotations

import numpy as np
import pytest

from dfem.io import plot

N = 20


def _ydata(fig, ax=0, line=0):
    return np.asarray(fig.axes[ax].lines[line].get_ydata(), float)


def test_mohr_coulomb_fit_recovers_the_line():
    sn = np.array([0.3, 0.6, 1.0, 2.0]) * 1e6
    c, phi = 1.2e6, 37.0
    tau = c + sn * np.tan(np.radians(phi))
    c_fit, phi_fit = plot.mohr_coulomb_fit(sn, tau)
    # exact data: only round-off of a 2x2 normal-equation solve (1e-9 relative)
    assert c_fit == pytest.approx(c, rel=1e-9)
    assert phi_fit == pytest.approx(phi, rel=1e-9)
    with pytest.raises(ValueError):
        plot.mohr_coulomb_fit([1e6, 1e6], [1e6, 2e6])


def test_envelope_draws_points_fit_and_branches(tmp_path):
    sn = np.array([0.5, 1.0, 2.0]) * 1e6
    tau = 1e6 + 0.7 * sn
    fig = plot.plot_envelope(sn, tau, tmp_path / "env.png",
                             branches={"analytic": lambda s: 2e6 + 0.5 * s,
                                       "table": (sn, tau * 1.1)})
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), tau * 1e-6)  # points in MPa
    fit = ax.lines[1]
    np.testing.assert_allclose(fit.get_ydata(), 1.0 + 0.7 * np.asarray(fit.get_xdata()),
                               rtol=1e-9)  # the MC line through exact data
    np.testing.assert_allclose(ax.lines[2].get_ydata(),
                               2.0 + 0.5 * np.asarray(ax.lines[2].get_xdata()), rtol=1e-12)
    np.testing.assert_allclose(ax.lines[3].get_ydata(), tau * 1.1e-6)
    assert "c = 1.00 MPa" in ax.lines[1].get_label()
    assert (tmp_path / "env.png").stat().st_size > 1000


def test_envelope_draws_runs_without_a_peak_open_and_fits_only_the_peaks(tmp_path):
    sn = np.array([0.5, 1.0, 2.0, 2.4]) * 1e6
    tau = 1e6 + 0.7 * sn
    tau[-1] *= 1.5  # a hardening run's maximum at the end: not on the strength line
    fig = plot.plot_envelope(sn, tau, None, peaked=[True, True, True, False])
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), tau[:3] * 1e-6)
    assert ax.lines[1].get_markerfacecolor() == "none"
    np.testing.assert_allclose(ax.lines[1].get_ydata(), tau[3:] * 1e-6)
    assert "no peak" in ax.lines[1].get_label()
    # the fit goes through the three peaks exactly (round-off of the 2x2 solve)
    assert "c = 1.00 MPa" in ax.lines[2].get_label()


def test_direct_shear_plot_in_mpa_and_mm():
    u = np.linspace(0, 2e-3, N)
    tau = 1e6 * np.sin(u / 2e-3 * np.pi)
    dil = u * 0.05
    fig = plot.plot_direct_shear({"shear_displacement": u, "shear_stress": tau,
                                  "normal_displacement": dil, "normal_stress": np.full(N, 1e6)})
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xdata(), u * 1e3)
    np.testing.assert_allclose(_ydata(fig), tau * 1e-6)
    np.testing.assert_allclose(_ydata(fig, ax=1), dil * 1e3)
    assert "1.00 MPa" in fig.axes[0].get_title()


def test_stress_strain_accepts_a_structured_array():
    h = np.zeros(N, dtype=[("axial_strain", float), ("axial_stress", float),
                           ("lateral_strain", float)])
    h["axial_strain"] = np.linspace(0, 2e-3, N)
    h["axial_stress"] = 4e9 * h["axial_strain"]
    h["lateral_strain"] = -0.2 * h["axial_strain"]
    fig = plot.plot_stress_strain(h)
    np.testing.assert_allclose(_ydata(fig), h["axial_stress"] * 1e-6)
    np.testing.assert_allclose(fig.axes[0].lines[1].get_xdata(), h["lateral_strain"] * 1e3)


def test_crack_counts_and_energy():
    t = np.linspace(0, 1e-3, N)
    fig = plot.plot_crack_counts({"time": t, "cracks_tension": np.arange(N),
                                  "cracks_shear": np.arange(N) // 2})
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xdata(), t * 1e3)
    np.testing.assert_allclose(_ydata(fig, line=2), np.arange(N) + np.arange(N) // 2)
    e = {"time": t, "boundary_work": 2 * t, "strain_energy": t, "kinetic_energy": 0.5 * t}
    fig = plot.plot_energy(e)
    labels = [ln.get_label() for ln in fig.axes[0].lines]
    assert labels[-1] == "residual"
    np.testing.assert_allclose(fig.axes[0].lines[-1].get_ydata(), 0.5 * t)


def test_history_rows_as_a_list_of_dicts():
    rows = [{"time": 0.0, "cracks_tension": 0}, {"time": 1e-3, "cracks_tension": 2,
                                                  "cracks_shear": 1}]
    h = plot.history_columns(rows)
    np.testing.assert_array_equal(h["cracks_tension"], [0, 2])
    assert np.isnan(h["cracks_shear"][0]) and h["cracks_shear"][1] == 1


def test_a_long_title_is_wrapped_inside_the_figure():
    """A scene's title with the test's parameters appended used to run past both edges of
    the direct shear figure (the demo's own title did). Titles are drawn with matplotlib's
    ``wrap=True``, which breaks them at the figure's edges; the drawn title must lie inside."""
    u = np.linspace(0.0, 2e-3, N)
    h = {"shear_displacement": u, "shear_stress": 1e9 * u, "normal_displacement": 0.1 * u,
         "normal_stress": np.full(N, 1e6)}
    title = "Direct shear, k = 0.5, closed joints, 1 MPa (normal stress 1 MPa, k = 0.5, seed 1)"
    fig = plot.plot_direct_shear(h, title=title)
    fig.canvas.draw()
    box = fig.axes[0].title.get_window_extent()
    frame = fig.bbox
    assert box.x0 >= frame.x0 and box.x1 <= frame.x1, (box, frame)
