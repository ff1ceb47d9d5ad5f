"""
A laboratory test from a scene file
===================================

The Brazilian disc of ``examples/brazilian.toml`` (a 50 mm disc of Voronoi blocks squeezed
between two platens), made small with overrides: the same ``KEY=VALUE`` strings as
``dfem run --set``. With 12 mm blocks and 5 mm zones instead of the example's 7 and
2.5 mm the run takes seconds; the tensile strength it gives is that of this coarse
specimen, not the example's (docs: Laboratory tests, "Brazilian").
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import dfem

try:
    EXAMPLES = Path(__file__).resolve().parents[1]  # examples/
except NameError:  # sphinx-gallery runs the script in its own folder, without __file__
    EXAMPLES = Path.cwd().parent

scene = dfem.load_scene(EXAMPLES / "brazilian.toml", [
    "tessellation.edge_length=0.012",  # [m]
    "mesh.zone_size=5e-3",  # [m]
    "solver.threads=1",
    "output.vtu_every=0",  # no VTU frames: only result.json and history.csv
])
print(scene.title, "-", scene.test.kind)

# %%
# :func:`dfem.run_scene` builds the test from its template and runs it to the stop rule
# (here 90 % of the peak load after the peak); the run folder gets ``result.json`` and
# ``history.csv``. The returned dictionary is the content of ``result.json``.

out = Path(tempfile.mkdtemp()) / "brazilian"
result = dfem.run_scene(scene, out, progress=False, pictures=False)
print(f"{result['blocks']} blocks, {result['zones']} zones, {result['cycles']} cycles")
print(f"tensile strength {result['tensile_strength'] * 1e-6:.3f} MPa "
      f"(peak load {result['peak_load'] * 1e-3:.1f} kN per m of thickness)")

# %%
# The history, read back with :func:`dfem.load_run`: one row every
# ``output.history_every`` steps.

h = dfem.load_run(out).history
fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(h["diametral_strain"] * 1e3, h["tensile_stress"] * 1e-6)
ax.set_xlabel("diametral strain [1e-3]")
ax.set_ylabel("tensile stress 2P / (pi D t) [MPa]")
ax.set_title("Brazilian disc, 50 mm, 12 mm blocks")
fig.tight_layout()
plt.show()
