"""Crack map, field views and GIF, rendered off-screen; the one-call picture writer."""

from __future__ import annotations

import logging
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from output_fixtures import build

pv = pytest.importorskip("pyvista")
Image = pytest.importorskip("PIL.Image")

from dfem.io import render  # noqa: E402
from dfem.io.fields import STATE_FAILED_SHEAR, STATE_FAILED_TENSION, contact_arrays  # noqa: E402

TENSION_RGB = (214, 39, 40)  # render.CRACK_STYLE colours
SHEAR_RGB = (31, 119, 180)


@pytest.fixture(scope="module")
def broken():
    model, state, contacts, solver, _ = build(steps=600)
    return model, state, contacts


def _pixels(path, rgb, tol=40):
    img = np.asarray(Image.open(path).convert("RGB")).astype(int)
    return int(np.count_nonzero(np.abs(img - np.array(rgb)).max(axis=2) < tol))


def test_failed_line_cells_sit_where_the_crack_list_puts_them(broken):
    model, state, contacts = broken
    cracks = contacts.cracks
    assert len(cracks["node"]) > 5 and set(cracks["mode"]) == {"tension", "shear"}
    grid = render.contacts_grid(contact_arrays(contacts, state.node_x))
    layers = render.crack_layers(grid)  # exactly what render_crack_map draws
    for mode, state_code in (("tension", STATE_FAILED_TENSION), ("shear", STATE_FAILED_SHEAR)):
        g = layers[mode]
        assert np.all(g.cell_data["state"] == state_code)
        # one contact = one or two line cells: per contact row
        row, first = np.unique(g.cell_data["contact_id"], return_index=True)
        nodes = g.cell_data["node_id"][first]
        pos = g.cell_data["position"][first, :2]
        sel = cracks["mode"] == mode
        assert Counter(nodes.tolist()) == Counter(cracks["node"][sel].tolist())
        # positions: the crack list holds the node at failure, the frame the node now; they
        # differ by the node's motion since failure, at most 2 max|u| (4e-5 m here), far
        # below the 4 mm zone size that separates different contact nodes
        tol = 2 * np.abs(state.node_u(model)).max() + 1e-12
        assert tol < 1e-4
        crack_xy = {n: (x, y) for n, x, y in zip(cracks["node"][sel], cracks["x"][sel],
                                                 cracks["y"][sel], strict=True)}
        for n, p in zip(nodes, pos, strict=True):
            assert np.hypot(*(p - crack_xy[n])) <= tol
        # the line cells touch the contact point
        pts = np.asarray(g.points)[:, :2].reshape(-1, 2, 2)
        ends = np.minimum(np.linalg.norm(pts[:, 0] - g.cell_data["position"][:, :2], axis=1),
                          np.linalg.norm(pts[:, 1] - g.cell_data["position"][:, :2], axis=1))
        assert ends.max() == 0.0
    assert layers["intact"] is not None and layers["intact"].n_cells > 0


def test_dropped_contacts_still_show_as_cracks(broken):
    model, state, contacts = broken
    full = contact_arrays(contacts, state.node_x)

    class Dropped:  # the same contacts with the first failed one removed from the list
        def __init__(self, c, drop):
            self._c, self._keep = c, np.delete(np.arange(c.count), drop)
            self.count = len(self._keep)
            self.cside = c.cside[: c.count][self._keep]
            self.et, self.laws, self.cracks = c.et, c.laws, c.cracks

        def __getattr__(self, k):
            return np.asarray(getattr(self._c, k))[self._keep]

    drop = int(np.flatnonzero(full.fail != 0)[0])
    arr = contact_arrays(Dropped(contacts, drop), state.node_x)
    assert arr.count == full.count and arr.active.sum() == full.count - 1
    ghost = np.flatnonzero(arr.active == 0)[0]
    assert arr.node[ghost] == full.node[drop] and arr.fail[ghost] == full.fail[drop]
    assert arr.fail_time[ghost] == full.fail_time[drop]


def test_crack_map_png_shows_tension_and_shear_colours(broken, tmp_path):
    model, state, contacts = broken
    blocks = render.blocks_grid(model, state)
    lines = render.contacts_grid(contact_arrays(contacts, state.node_x))
    path = render.render_crack_map(blocks, lines, tmp_path / "crack_map.png")
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape[0] > 100 and img.shape[1] == render.WIDTH
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 10  # not a single colour
    # thousands of pixels of each crack colour (lines 4 px wide, tens of mm long)
    assert _pixels(path, TENSION_RGB) > 500
    assert _pixels(path, SHEAR_RGB) > 100


def test_crack_map_legend_lies_inside_the_picture(broken, tmp_path, monkeypatch):
    """All four legend labels are drawn whole in a picture of the demo's size (1600 x 1346
    px): no ink in the right-most columns beside the legend. VTK's legend box scaled its
    text with the picture's height and let "joint / unbonded" run past the edge there."""
    model, state, contacts = broken
    layers = render.crack_layers

    def four_layers(grid):  # the fixture has no joints: show its intact flaws as "other" too
        out = layers(grid)
        return {**out, "other": out["intact"]}

    plotter = render._plotter

    def demo_size(bounds, width=render.WIDTH):
        p = plotter(bounds, width)
        p.window_size = (1600, 1346)  # the demo's crack map (examples/direct_shear.toml)
        return p

    monkeypatch.setattr(render, "crack_layers", four_layers)
    monkeypatch.setattr(render, "_plotter", demo_size)
    blocks = render.blocks_grid(model, state)
    lines = render.contacts_grid(contact_arrays(contacts, state.node_x))
    img = np.asarray(Image.open(render.render_crack_map(
        blocks, lines, tmp_path / "crack_map.png")).convert("RGB")).astype(int)
    assert img.shape[:2] == (1346, 1600)
    ink = np.abs(img - 255).sum(axis=2) > 30
    top = ink[:250]  # the legend's rows (the specimen starts lower)
    assert top[:, 1200:].sum() > 500  # the legend is there
    # 10 px: the text must end before the edge, not touch it
    assert not top[:, -10:].any()


def test_field_views_are_not_blank(broken, tmp_path):
    model, state, contacts = broken
    blocks = render.blocks_grid(model, state)
    for name, scale, unit in (("von_mises", 1e-6, "MPa"), ("displacement", 1e3, "mm")):
        p = render.render_field(blocks, name, tmp_path / f"{name}.png", scale=scale, unit=unit)
        img = np.asarray(Image.open(p).convert("RGB"))
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 20  # a colour map, not flat


def test_write_run_pictures_writes_all_and_survives_a_broken_renderer(broken, tmp_path,
                                                                      monkeypatch, caplog):
    model, state, contacts = broken
    hist = {"step": np.arange(5) * 100, "time": np.linspace(0, state.time, 5),
            "shear_displacement": np.linspace(0, 1e-3, 5),
            "shear_stress": np.array([0, 1, 2, 1.5, 1.2]) * 1e6,
            "normal_displacement": np.linspace(0, 5e-5, 5),
            "cracks_tension": [0, 1, 3, 8, 9], "cracks_shear": [0, 0, 1, 2, 2]}
    energy = {"time": hist["time"], "boundary_work": np.linspace(0, 1, 5),
              "strain_energy": np.linspace(0, 0.5, 5), "kinetic_energy": np.zeros(5)}
    out = render.write_run_pictures(tmp_path / "ok", model, state, contacts, hist,
                                    "direct_shear", energy=energy)
    for name in ("crack_map.png", "stress.png", "displacement.png", "shear.png",
                 "cracks.png", "energy.png"):
        assert out[name] is not None and Path(out[name]).stat().st_size > 1000, name

    def boom(*a, **k):
        raise RuntimeError("no OpenGL")

    monkeypatch.setattr(render, "render_crack_map", boom)
    monkeypatch.setattr(render, "render_field", boom)
    with caplog.at_level(logging.WARNING, logger="dfem.io.render"):
        out = render.write_run_pictures(tmp_path / "bad", model, state, contacts, hist, "ucs")
    assert out["stress.png"] is None and "no OpenGL" in caplog.text
    assert Path(out["crack_map.png"]).stat().st_size > 1000  # matplotlib fallback


def test_crack_growth_gif_from_written_frames(broken, tmp_path):
    from dfem.io.vtu import FrameWriter
    from dfem.mechanics.contact.driver import run_with_contacts

    model, state, contacts, solver, _ = build(steps=0)
    w = FrameWriter(tmp_path, every=200)
    w.maybe_write(model, state, contacts)
    for _ in range(3):
        run_with_contacts(solver, state, contacts, 200, chunk=200)
        w.maybe_write(model, state, contacts)
    path = render.crack_growth_gif(tmp_path)
    gif = Image.open(path)
    assert gif.n_frames == 4


def test_renders_with_no_display_in_a_fresh_process(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    code = ("import pyvista as pv; from dfem.io import render; "
            "g = pv.Plane().cast_to_unstructured_grid(); "
            f"render.render_crack_map(g, None, r'{tmp_path / 'x.png'}')")
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "x.png").stat().st_size > 1000
