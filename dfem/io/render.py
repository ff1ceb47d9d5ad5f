"""Off-screen pictures of a run with pyvista: crack map, stress and displacement views, GIF.

Everything renders with ``pyvista.Plotter(off_screen=True)``; no display is needed (VTK's
EGL or OSMesa render window; on this project's CI VTK picks EGL with Mesa llvmpipe).
:func:`write_run_pictures` is the one call a test template makes at the end of a run; it
never raises on a rendering failure, it logs a warning (and falls back to matplotlib for the
crack map), so a missing GL cannot kill a finished run.

Colours of the crack map: tension cracks red, shear cracks blue, intact bonded contacts
(flaws) faint grey, other unbroken contacts (joints, new contacts) dark grey.
"""

from __future__ import annotations

import logging
import os
from pathlib import Path

import numpy as np

from dfem.io.fields import (
    STATE_FAILED_SHEAR,
    STATE_FAILED_TENSION,
    STATE_INTACT,
    ContactArrays,
    contact_arrays,
)
from dfem.io.results import atomic_target

log = logging.getLogger(__name__)

if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
    # no display: let VTK open its EGL window directly (it would try X first, print
    # "bad X server connection" and fall back); VTK still falls back to OSMesa if needed
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

BLOCK_COLOR = "#e9e4d8"
CRACK_STYLE = {  # layer -> (colour, line width [px], legend label)
    "intact": ("#b4b4b4", 1.0, "intact flaw"),
    "other": ("#505050", 1.5, "joint / unbonded"),
    "tension": ("#d62728", 4.0, "tension crack"),
    "shear": ("#1f77b4", 4.0, "shear crack"),
}
WIDTH = 1600  #: picture width [px]; the height follows the specimen's aspect ratio
LEGEND_FONT = 12  #: crack map legend font size [pt]
#: the legend's left edge from the picture's right edge [px]: room for the longest label
#: ("joint / unbonded", about 200 px at LEGEND_FONT) and a margin
LEGEND_RIGHT_PX = 260
LEGEND_TOP_PX = 60  #: the first legend line's baseline below the picture's top edge [px]
LEGEND_LINE_PX = 26  #: legend line spacing [px]: LEGEND_FONT plus a gap


# ---------------------------------------------------------------------------- datasets
def blocks_grid(model, state, *, plane: str = "strain"):
    """The zones frame of ``state`` (see :func:`dfem.io.vtu.zones_mesh`) as a pyvista grid."""
    import pyvista as pv

    from dfem.io.vtu import zones_mesh

    return pv.from_meshio(zones_mesh(model, state, plane=plane))


def contacts_grid(arrays: ContactArrays):
    """Contact line cells (see :func:`dfem.io.vtu.contacts_mesh`) as a pyvista grid."""
    import pyvista as pv

    from dfem.io.vtu import contacts_mesh

    return pv.from_meshio(contacts_mesh(arrays))


def crack_layers(contacts_grid) -> dict:
    """Split contact line cells into the crack map layers.

    Returns a dict layer -> pyvista grid of the cells in that layer (or None when empty):
    ``tension`` (state 3), ``shear`` (state 4), ``intact`` (state 0 and bonded), ``other``.
    """
    if contacts_grid is None or contacts_grid.n_cells == 0:
        return dict.fromkeys(CRACK_STYLE)
    st = np.asarray(contacts_grid.cell_data["state"])
    bonded = np.asarray(contacts_grid.cell_data["bonded"])
    masks = {"tension": st == STATE_FAILED_TENSION, "shear": st == STATE_FAILED_SHEAR,
             "intact": (st == STATE_INTACT) & (bonded != 0)}
    masks["other"] = ~(masks["tension"] | masks["shear"] | masks["intact"])
    return {k: (contacts_grid.extract_cells(np.flatnonzero(m)) if m.any() else None)
            for k, m in masks.items()}


# ---------------------------------------------------------------------------- rendering
def _plotter(bounds, width: int = WIDTH):
    import pyvista as pv

    span_x = max(bounds[1] - bounds[0], 1e-12)
    span_y = max(bounds[3] - bounds[2], 1e-12)
    height = int(np.clip(width * span_y / span_x * 1.1 + 120, 300, 2 * width))
    p = pv.Plotter(off_screen=True, window_size=(width, height))
    p.set_background("white")
    return p


def _frame_camera(p, bounds) -> None:
    p.view_xy()
    p.enable_parallel_projection()
    p.reset_camera(bounds=bounds)
    span_x = bounds[1] - bounds[0]
    span_y = bounds[3] - bounds[2]
    w, h = p.window_size
    # parallel scale = half the visible height; fit both directions with a 6 % margin
    p.camera.parallel_scale = 0.53 * max(span_y, span_x * h / w)


def _save(p, path) -> Path:
    path = Path(path)
    with atomic_target(path) as tmp:
        p.screenshot(tmp)
    p.close()
    return path


def render_crack_map(blocks, contacts=None, path=None, *, title: str = "",
                     return_image: bool = False):
    """Deformed blocks with the contacts coloured by failure mode.

    Parameters
    ----------
    blocks : pyvista grid of a zones frame (:func:`blocks_grid` or a ``zones_*.vtu``).
    contacts : pyvista grid of a contacts frame, or None.
    path : PNG to write (atomically), or None.
    return_image : return the RGB image (h, w, 3) uint8 instead of the path.
    """
    b = blocks.bounds
    p = _plotter(b)
    p.add_mesh(blocks, color=BLOCK_COLOR, show_edges=False, lighting=False)
    layers = crack_layers(contacts)
    for name in ("intact", "other", "shear", "tension"):
        g = layers[name]
        if g is None:
            continue
        color, lw, label = CRACK_STYLE[name]
        p.add_mesh(g, color=color, line_width=lw, lighting=False, label=label)
    # the legend as text lines at fixed pixel positions: VTK's legend box scales its text
    # to the box height and lets long labels ("joint / unbonded") run past the window edge
    w, h = p.window_size
    shown = [k for k in ("intact", "other", "shear", "tension") if layers[k] is not None]
    for i, name in enumerate(shown):
        color, _, label = CRACK_STYLE[name]
        y = h - LEGEND_TOP_PX - LEGEND_LINE_PX * i
        p.add_text(f"\u2014 {label}", position=(w - LEGEND_RIGHT_PX, y), font_size=LEGEND_FONT,
                   color=color)
    if title:
        p.add_text(title, font_size=10, color="black", position="upper_left")
    _frame_camera(p, b)
    if return_image:
        img = p.screenshot(return_img=True)
        p.close()
        return img
    return _save(p, path)


def render_field(blocks, scalars: str, path, *, title: str = "", scale: float = 1.0,
                 unit: str = "", cmap: str = "viridis", component: int | None = None):
    """A cell or point field of a zones frame on the deformed blocks, written as PNG.

    ``scale`` multiplies the values (e.g. 1e-6 for MPa); a vector field is shown as its
    magnitude unless ``component`` is given.
    """
    g = blocks.copy(deep=False)
    data = g.cell_data if scalars in g.cell_data else g.point_data
    v = np.asarray(data[scalars], float)
    if v.ndim == 2:
        v = v[:, component] if component is not None else np.linalg.norm(v, axis=1)
    label = f"{title or scalars} [{unit}]" if unit else (title or scalars)
    data[label] = v * scale
    p = _plotter(g.bounds)
    p.add_mesh(g, scalars=label, cmap=cmap, lighting=False, show_edges=False,
               scalar_bar_args={"title": label, "color": "black", "vertical": False,
                                "position_x": 0.25, "position_y": 0.02, "width": 0.5})
    _frame_camera(p, g.bounds)
    return _save(p, path)


def crack_growth_gif(folder, path=None, *, fps: float = 4.0, max_frames: int = 60) -> Path:
    """GIF of the crack map over the frames of ``folder/run.pvd`` (at most ``max_frames``,
    evenly picked, the last always kept). Needs Pillow (a matplotlib dependency)."""
    from PIL import Image

    from dfem.io.load import load_run

    run = load_run(folder)
    n = len(run.frames)
    if n == 0:
        raise FileNotFoundError(f"{folder}: run.pvd lists no frames")
    pick = np.unique(np.linspace(0, n - 1, min(n, max_frames)).round().astype(int))
    cframes = {round(t, 15): k for k, (t, _) in enumerate(run.contact_frames._entries)}
    images = []
    for i in pick:
        t, zones = run.frames[int(i)]
        k = cframes.get(round(t, 15))
        lines = run.contact_frames[k][1] if k is not None else None
        img = render_crack_map(zones, lines, title=f"t = {t * 1e3:.3f} ms", return_image=True)
        images.append(Image.fromarray(np.asarray(img)[..., :3]))
    # a common size (the specimen may grow as blocks fly apart)
    w, h = images[-1].size
    images = [im.resize((w, h)) if im.size != (w, h) else im for im in images]
    path = Path(path or Path(folder) / "crack_growth.gif")
    with atomic_target(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=int(1000 / fps), loop=0)
    return path


# ---------------------------------------------------------------------------- one call
def _safely(written: dict, name: str, fn, *args, **kw) -> None:
    try:
        written[name] = fn(*args, **kw)
    except Exception as exc:  # noqa: BLE001 -- a picture must never kill a finished run
        log.warning("dfem: could not write %s (%s: %s)", name, type(exc).__name__, exc)
        written[name] = None


def _plot_to(path, fn, *args, **kw) -> Path:
    import matplotlib.pyplot as plt

    with atomic_target(path) as tmp:
        fig = fn(*args, path=None, **kw)
        fig.savefig(tmp, format=Path(path).suffix.lstrip(".") or "png")
        plt.close(fig)
    return Path(path)


def write_run_pictures(folder, model, state, contacts=None, history=None, kind: str = "none",
                       *, plane: str = "strain", energy: dict | None = None, gif: bool = False,
                       title: str = "") -> dict:
    """Write the standard pictures of a finished run into ``folder``; never raises.

    Parameters
    ----------
    folder : run output folder.
    model, state : dfem Model and final State.
    contacts : dfem.mechanics.contact.Contacts, ContactArrays or None.
    history : dict of 1D arrays or structured array with the history.csv columns, or None.
    kind : the scene's ``test.kind`` ("ucs", "biaxial", "direct_shear", "brazilian",
        "none").
    plane : blocks' plane assumption ("strain" / "stress"), for the stress view.
    energy : optional dict of energy histories (``time`` plus terms [J/m]) for energy.png.
    gif : also write ``crack_growth.gif`` from the frames in ``folder/run.pvd``.

    Returns
    -------
    dict picture name -> Path written, or None where it failed (a warning is logged).
    Names: ``crack_map.png``, ``stress.png`` (von Mises), ``displacement.png``, and by
    kind ``stress_strain.png`` (ucs, biaxial, brazilian), ``shear.png`` (direct_shear), plus
    ``cracks.png``, ``energy.png``, ``crack_growth.gif`` when their data is given.
    """
    from dfem.io import plot

    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    written: dict = {}
    arrays = None
    if contacts is not None:
        _safely(written, "contacts", lambda: contacts if isinstance(contacts, ContactArrays)
                else contact_arrays(contacts, state.node_x))
        arrays = written.pop("contacts")
    try:
        blocks = blocks_grid(model, state, plane=plane)
        lines = contacts_grid(arrays) if arrays is not None else None
    except Exception as exc:  # noqa: BLE001
        log.warning("dfem: no pyvista datasets for the pictures (%s: %s)",
                    type(exc).__name__, exc)
        blocks = lines = None
    if blocks is not None:
        _safely(written, "crack_map.png", render_crack_map, blocks, lines,
                out / "crack_map.png", title=title)
        _safely(written, "stress.png", render_field, blocks, "von_mises",
                out / "stress.png", title="von Mises stress", scale=1e-6, unit="MPa",
                cmap="inferno")
        _safely(written, "displacement.png", render_field, blocks, "displacement",
                out / "displacement.png", title="displacement", scale=1e3, unit="mm")
    if written.get("crack_map.png") is None:
        log.warning("dfem: crack map falls back to matplotlib")
        _safely(written, "crack_map.png", _plot_to, out / "crack_map.png",
                plot.plot_crack_map, state.node_x, model.zone_nodes, arrays, title=title)
    if history is not None:
        h = plot.history_columns(history)
        if kind in ("ucs", "biaxial") and "axial_stress" in h and "axial_strain" in h:
            _safely(written, "stress_strain.png", _plot_to, out / "stress_strain.png",
                    plot.plot_stress_strain, h, title=title)
        # the Brazilian test once wrote no curve: its history has no axial
        # columns, and docs/output.md promised one
        if kind == "brazilian" and "tensile_stress" in h and "diametral_strain" in h:
            _safely(written, "stress_strain.png", _plot_to, out / "stress_strain.png",
                    plot.plot_brazilian, h, title=title)
        if kind == "direct_shear" and "shear_stress" in h and "shear_displacement" in h:
            _safely(written, "shear.png", _plot_to, out / "shear.png", plot.plot_direct_shear,
                    h, title=title)
        if "cracks_tension" in h or "cracks_shear" in h:
            _safely(written, "cracks.png", _plot_to, out / "cracks.png",
                    plot.plot_crack_counts, h, title=title)
    if energy:
        _safely(written, "energy.png", _plot_to, out / "energy.png", plot.plot_energy, energy,
                title=title)
    if gif and (out / "run.pvd").exists():
        _safely(written, "crack_growth.gif", crack_growth_gif, out)
    return written


__all__ = ["blocks_grid", "contacts_grid", "crack_growth_gif", "crack_layers",
           "render_crack_map", "render_field", "write_run_pictures"]
