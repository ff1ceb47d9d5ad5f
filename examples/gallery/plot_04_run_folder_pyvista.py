"""
Reading a run folder into pyvista
=================================

A run folder holds ``result.json``, ``history.csv`` and, every ``output.vtu_every``
steps, a VTU frame of the zones and one of the contacts, listed in ``run.pvd`` (the
format is in the docs: Run output). :func:`dfem.load_run` reads it: ``run.frames[i]`` is
``(time [s], pyvista.UnstructuredGrid)``, read from disk on first use, so a long run
costs nothing until a frame is looked at.

The run here is the small Brazilian disc of the first example, with a frame every 10,000
steps.
"""

import os
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pyvista

import dfem

# no display on a build machine: VTK's off-screen EGL window directly (else it tries X
# first and prints a warning before falling back)
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("VTK_DEFAULT_OPENGL_WINDOW", "vtkEGLRenderWindow")

try:
    EXAMPLES = Path(__file__).resolve().parents[1]  # examples/
except NameError:  # sphinx-gallery runs the script in its own folder, without __file__
    EXAMPLES = Path.cwd().parent
scene = dfem.load_scene(EXAMPLES / "brazilian.toml", [
    "tessellation.edge_length=0.012",  # [m]
    "mesh.zone_size=5e-3",  # [m]
    "solver.threads=1",
    "output.vtu_every=10000",  # [steps]
])
out = Path(tempfile.mkdtemp()) / "brazilian"
dfem.run_scene(scene, out, progress=False, pictures=False)

run = dfem.load_run(out)
print(f"{len(run.frames)} frames at t = {run.times[0]:.3g} ... {run.times[-1]:.3g} s")
time, zones = run.frames[len(run.frames) - 1]
time_c, contacts = run.contact_frames[len(run.contact_frames) - 1]
print(f"last frame: {zones.n_cells} cells (zones and rigid platens), {zones.n_points} points; "
      f"{contacts.n_cells} contacts")
print("zone arrays:", ", ".join(zones.cell_data.keys()))
print("contact arrays:", ", ".join(contacts.cell_data.keys()))

# %%
# The last frame in pyvista: the zones coloured by the maximum principal stress, the
# contacts drawn as lines. Rendered off screen and shown as an image.

plotter = pyvista.Plotter(off_screen=True, window_size=(600, 600))
plotter.add_mesh(zones, scalars="principal_max", cmap="coolwarm", show_edges=True,
                 edge_color="grey",
                 scalar_bar_args={"title": "max principal stress [Pa]", "fmt": "%.1e",
                                  "n_labels": 3})
plotter.add_mesh(contacts, color="black", line_width=2)
plotter.view_xy()
image = plotter.screenshot(return_img=True)
plotter.close()

fig, ax = plt.subplots(figsize=(5, 5))
ax.imshow(image)
ax.set_title(f"t = {time * 1e3:.2f} ms")
ax.set_axis_off()
fig.tight_layout()
plt.show()
