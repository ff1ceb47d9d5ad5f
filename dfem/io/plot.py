"""matplotlib figures (imported lazily; the Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dfem.geometry.tessellation import BOUNDARY, FLAW, JOINT


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def plot_tessellation(tess, mesh=None, path: str | Path | None = None, *, title: str = ""):
    """Blocks outlined in black, joints in red (open joints dashed), zones in light grey."""
    from matplotlib.collections import LineCollection

    plt = _plt()
    span = np.ptp(tess.region, axis=0)
    fig, ax = plt.subplots(figsize=(8, 8 * span[1] / span[0] + 0.6), dpi=150)
    if mesh is not None:
        p = mesh.node_x[mesh.zone_nodes]
        segs = np.concatenate([p[:, [0, 1]], p[:, [1, 2]], p[:, [2, 0]]])
        ax.add_collection(LineCollection(segs, colors="0.85", linewidths=0.3))
    seg = tess.vertices[tess.edges]
    for kind, color, lw in ((FLAW, "k", 0.7), (BOUNDARY, "k", 1.2)):
        sel = tess.edge_kind == kind
        ax.add_collection(LineCollection(seg[sel], colors=color, linewidths=lw))
    jsel = tess.edge_kind == JOINT
    if np.any(jsel):
        aperture = np.array([tess.joints[j].aperture for j in tess.edge_joint[jsel]])
        for open_, style in ((False, "solid"), (True, "dashed")):
            s = (aperture > 0) == open_
            if np.any(s):
                ax.add_collection(
                    LineCollection(seg[jsel][s], colors="tab:red", linewidths=2.0, linestyles=style)
                )
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(
        title or f"{len(tess.blocks)} blocks" + (f", {mesh.zone_count} zones" if mesh else ""),
        wrap=True,
    )
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
        plt.close(fig)
    return fig


# ---------------------------------------------------------------------------- run plots
# Each takes plain arrays / dicts named like the history.csv columns of the scene
# contract, SI units in, engineering units on the axes (MPa, mm), and returns the figure;
# with ``path`` it is also saved and closed.


def history_columns(history) -> dict:
    """A history as a dict name -> 1D float array (from a dict of arrays, a structured
    array or a list of row dicts)."""
    if isinstance(history, np.ndarray) and history.dtype.names:
        return {k: np.asarray(history[k], float) for k in history.dtype.names}
    if isinstance(history, list | tuple):
        keys = list(dict.fromkeys(k for row in history for k in row))
        return {k: np.array([np.nan if row.get(k) is None else row[k] for row in history],
                            float) for k in keys}
    return {k: np.asarray(v, float) for k, v in dict(history).items()}


def _finish(fig, path):
    fig.tight_layout()
    if path is not None:
        fig.savefig(path)
        _plt().close(fig)
    return fig


def _mark_peak(ax, x, y, fmt):
    if len(y) and np.any(np.isfinite(y)):
        i = int(np.nanargmax(y))
        ax.plot(x[i], y[i], "o", color="tab:red", ms=5, zorder=3)
        ax.annotate(fmt.format(y[i]), (x[i], y[i]), textcoords="offset points",
                    xytext=(6, 6), fontsize=8, color="tab:red")
        # headroom for the label above the peak, which would else sit on the frame
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, max(hi, y[i] + 0.1 * (hi - lo)))


def _strain_curve(eps, stress, *, ylabel: str, xlabel: str, title: str, fmt: str,
                  label: str | None = None, extra: tuple = ()):
    """(fig, ax) of a test's stress [Pa] against a strain [-], drawn in MPa and 1e-3, then
    the ``extra`` curves ((strain, stress, plot keywords), same units), the first curve's
    peak marked with ``fmt``."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2), dpi=150)
    s = stress * 1e-6
    ax.plot(eps * 1e3, s, color="k", lw=1.4, label=label)
    for x, y, kw in extra:
        ax.plot(x * 1e3, y * 1e-6, **kw)
    if extra:
        ax.legend(fontsize=8)
    _mark_peak(ax, eps * 1e3, s, fmt)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, wrap=True)
    ax.grid(alpha=0.3)
    return fig, ax


def plot_stress_strain(history, path: str | Path | None = None, *, title: str = ""):
    """UCS: axial stress [MPa] against axial strain (and lateral strain, dashed, if given).

    ``history``: ``axial_strain`` [-], ``axial_stress`` [Pa] (compression positive, as
    applied), optional ``lateral_strain`` [-].
    """
    h = history_columns(history)
    lateral = (() if "lateral_strain" not in h else
               ((h["lateral_strain"], h["axial_stress"],
                 {"color": "0.5", "lw": 1.2, "ls": "--", "label": "lateral"}),))
    fig, _ = _strain_curve(h["axial_strain"], h["axial_stress"], ylabel="axial stress [MPa]",
                           xlabel="strain [10$^{-3}$]", title=title or "Uniaxial compression",
                           fmt="{:.2f} MPa", label="axial", extra=lateral)
    return _finish(fig, path)


def plot_brazilian(history, path: str | Path | None = None, *, title: str = ""):
    """Brazilian: the tensile stress 2 F / (pi D t) [MPa] against the diametral strain
    (platen displacement / D), peak marked.

    ``history``: ``diametral_strain`` [-], ``tensile_stress`` [Pa].
    """
    h = history_columns(history)
    fig, _ = _strain_curve(h["diametral_strain"], h["tensile_stress"],
                           ylabel="tensile stress 2P / (pi D t) [MPa]",
                           xlabel="diametral strain (platen displacement / D) [10$^{-3}$]",
                           title=title or "Brazilian test", fmt="{:.3f} MPa")
    return _finish(fig, path)


def plot_direct_shear(history, path: str | Path | None = None, *, title: str = ""):
    """Direct shear: shear stress [MPa] and dilation (normal displacement) [mm] against the
    shear displacement [mm].

    ``history``: ``shear_displacement`` [m], ``shear_stress`` [Pa], optional
    ``normal_displacement`` [m] (positive = dilation) and ``normal_stress`` [Pa].
    """
    h = history_columns(history)
    plt = _plt()
    dil = "normal_displacement" in h
    fig, axes = plt.subplots(2 if dil else 1, 1, figsize=(6, 6 if dil else 4), dpi=150,
                             sharex=True, squeeze=False)
    u = h["shear_displacement"] * 1e3
    tau = h["shear_stress"] * 1e-6
    ax = axes[0, 0]
    ax.plot(u, tau, color="k", lw=1.4)
    _mark_peak(ax, u, tau, "{:.2f} MPa")
    ax.set_ylabel("shear stress [MPa]")
    sn = h.get("normal_stress")
    # the normal stress the platen held (the median of the history), beside the target the
    # title names
    sub = (f"; measured normal stress {np.nanmedian(sn) * 1e-6:.2f} MPa"
           if sn is not None and len(sn) and np.any(np.isfinite(sn)) else "")
    ax.set_title((title or "Direct shear") + sub, wrap=True)
    ax.grid(alpha=0.3)
    if dil:
        ax2 = axes[1, 0]
        ax2.plot(u, h["normal_displacement"] * 1e3, color="tab:green", lw=1.4)
        ax2.set_ylabel("dilation [mm]")
        ax2.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("shear displacement [mm]")
    return _finish(fig, path)


def plot_crack_counts(history, path: str | Path | None = None, *, x: str = "time",
                      title: str = ""):
    """Numbers of tension and shear cracks (and their sum) against ``x`` (``time`` [s] is
    shown in ms, any other column as is, e.g. ``shear_displacement`` or ``step``)."""
    h = history_columns(history)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=150)
    xv = h[x] * (1e3 if x == "time" else 1.0)
    nt = h.get("cracks_tension", np.zeros_like(xv))
    ns = h.get("cracks_shear", np.zeros_like(xv))
    ax.plot(xv, nt, color="tab:red", lw=1.4, label="tension")
    ax.plot(xv, ns, color="tab:blue", lw=1.4, label="shear")
    ax.plot(xv, nt + ns, color="k", lw=1.0, ls="--", label="total")
    ax.set_xlabel("time [ms]" if x == "time" else x)
    ax.set_ylabel("failed contacts")
    ax.set_title(title or "Cracks", wrap=True)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


#: energy terms plotted by :func:`plot_energy` when present: key -> (label, style)
ENERGY_TERMS = {
    "boundary_work": ("work of the boundaries", "k-"),
    "strain_energy": ("strain energy", "tab:blue"),
    "kinetic_energy": ("kinetic energy", "tab:orange"),
    "damping_work": ("damping work", "tab:green"),
    "friction_work": ("friction + bond release", "tab:red"),
    "contact_energy": ("contact (spring) energy", "tab:purple"),
    "spring_energy": ("spring energy", "tab:purple"),
}


def plot_energy(energy, path: str | Path | None = None, *, title: str = ""):
    """Energy budget [J/m] against time [ms]: the terms of :data:`ENERGY_TERMS` present in
    ``energy`` (a dict with ``time`` [s]), plus the balance residual if ``boundary_work``
    and stored terms are given (boundary work - strain - kinetic - dissipated)."""
    h = history_columns(energy)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4), dpi=150)
    t = h["time"] * 1e3
    for k, (label, style) in ENERGY_TERMS.items():
        if k in h:
            if "-" in style:
                ax.plot(t, h[k], style, lw=1.6, label=label)
            else:
                ax.plot(t, h[k], color=style, lw=1.3, label=label)
    if "boundary_work" in h:
        stored = sum(h[k] for k in ("strain_energy", "kinetic_energy", "damping_work",
                                    "friction_work", "contact_energy") if k in h)
        ax.plot(t, h["boundary_work"] - stored, color="0.5", ls=":", lw=1.0,
                label="residual")
    ax.set_xlabel("time [ms]")
    ax.set_ylabel("energy [J/m]")
    ax.set_title(title or "Energy budget", wrap=True)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def mohr_coulomb_fit(normal_stress, shear_stress) -> tuple[float, float]:
    """Least-squares Mohr-Coulomb line ``tau = c + sigma tan(phi)`` through peak points.

    Parameters
    ----------
    normal_stress, shear_stress : (k >= 2,) [Pa]

    Returns
    -------
    (cohesion [Pa], friction angle [deg])
    """
    s = np.asarray(normal_stress, float)
    t = np.asarray(shear_stress, float)
    ok = np.isfinite(s) & np.isfinite(t)
    if ok.sum() < 2 or np.ptp(s[ok]) == 0:
        raise ValueError("a Mohr-Coulomb fit needs at least two distinct normal stresses")
    slope, c = np.polyfit(s[ok], t[ok], 1)
    return float(c), float(np.degrees(np.arctan(slope)))


def plot_envelope(normal_stress, shear_stress, path: str | Path | None = None, *,
                  fit: bool = True, branches: dict | None = None, title: str = "",
                  label: str = "dfem", peaked=None):
    """Strength envelope: peak shear stress against normal stress [MPa].

    Parameters
    ----------
    normal_stress, shear_stress : (k,) [Pa] the measured points.
    fit : draw the least-squares Mohr-Coulomb line (:func:`mohr_coulomb_fit`).
    branches : optional analytic curves, name -> callable ``tau(sigma)`` [Pa -> Pa] or a
        pair of arrays ``(sigma, tau)`` [Pa].
    peaked : optional (k,) bools: False draws the point open, labelled as having no peak
        (a maximum up to where the run stopped, not a strength; dfem.labtests.peak).
    """
    s = np.asarray(normal_stress, float)
    t = np.asarray(shear_stress, float)
    ok = np.ones(len(s), bool) if peaked is None else np.asarray(peaked, bool)
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.5), dpi=150)
    ax.plot(s[ok] * 1e-6, t[ok] * 1e-6, "o", color="k", label=label)
    if not ok.all():
        ax.plot(s[~ok] * 1e-6, t[~ok] * 1e-6, "o", mfc="none", color="k",
                label="no peak (maximum at the end of the run)")
    hi = max(float(np.nanmax(s)) if len(s) else 1.0, 1e-30) * 1.1
    grid = np.linspace(0.0, hi, 100)
    if fit and ok.sum() >= 2:  # the points with a peak only: a maximum is not a strength
        c, phi = mohr_coulomb_fit(s[ok], t[ok])
        ax.plot(grid * 1e-6, (c + grid * np.tan(np.radians(phi))) * 1e-6, "k--", lw=1.0,
                label=f"Mohr-Coulomb fit: c = {c * 1e-6:.2f} MPa, $\\phi$ = {phi:.1f}°")
    for k, (name, br) in enumerate((branches or {}).items()):
        if callable(br):
            xs, ys = grid, np.asarray([br(v) for v in grid], float)
        else:
            xs, ys = (np.asarray(a, float) for a in br)
        ax.plot(xs * 1e-6, ys * 1e-6, color=f"C{k}", lw=1.3, label=name)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_xlabel("normal stress [MPa]")
    ax.set_ylabel("peak shear stress [MPa]")
    ax.set_title(title or "Strength envelope", wrap=True)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


def plot_crack_map(node_x, zone_nodes, contacts=None, path: str | Path | None = None, *,
                   title: str = ""):
    """matplotlib crack map (the fallback of :func:`dfem.io.render.render_crack_map`).

    ``node_x`` (n, 2) [m] current positions, ``zone_nodes`` (m, 3), ``contacts`` a
    :class:`dfem.io.fields.ContactArrays` or None. Colours as the pyvista crack map.
    """
    from matplotlib.collections import LineCollection, PolyCollection

    from dfem.io.fields import STATE_FAILED_SHEAR, STATE_FAILED_TENSION, STATE_INTACT

    x = np.asarray(node_x, float)
    plt = _plt()
    span = np.ptp(x, axis=0) if len(x) else np.ones(2)
    fig, ax = plt.subplots(figsize=(8, 8 * span[1] / max(span[0], 1e-30) + 0.6), dpi=150)
    ax.add_collection(PolyCollection(x[np.asarray(zone_nodes)], facecolors="#e9e4d8",
                                     edgecolors="none"))
    if contacts is not None and len(contacts.cell_row):
        st = contacts.state[contacts.cell_row]
        bonded = contacts.bonded[contacts.cell_row]
        layers = {"intact flaw": ((st == STATE_INTACT) & (bonded != 0), "#b4b4b4", 0.5),
                  "tension crack": (st == STATE_FAILED_TENSION, "#d62728", 2.0),
                  "shear crack": (st == STATE_FAILED_SHEAR, "#1f77b4", 2.0)}
        other = ~(layers["intact flaw"][0] | layers["tension crack"][0]
                  | layers["shear crack"][0])
        layers["joint / unbonded"] = (other, "#505050", 0.8)
        for name in ("intact flaw", "joint / unbonded", "shear crack", "tension crack"):
            sel, color, lw = layers[name]
            if sel.any():
                ax.add_collection(LineCollection(contacts.seg[sel], colors=color,
                                                 linewidths=lw, label=name))
        ax.legend(fontsize=7, loc="upper right")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title or "Crack map", wrap=True)
    return _finish(fig, path)
