"""
A strength envelope and its figure
==================================

:func:`dfem.envelope` runs the direct shear test of a scene at several normal stresses
and writes ``envelope.csv`` and ``envelope.png``: the peaks against the normal stress with
the analytic branches of the scene's materials (the tension cutoff, the Coulomb line of
the flaws and the persistence-weighted average of flaws and joint). Here with two normal
stresses, coarse blocks and a short run: the shear stops after 1 mm, before most
specimens peak, so this shows the workflow, not the strength (the converged envelopes are
in the docs: Laboratory tests, "The paper's studies, measured").
"""

import tempfile
from pathlib import Path

import matplotlib.pyplot as plt

import dfem

try:
    EXAMPLES = Path(__file__).resolve().parents[1]  # examples/
except NameError:  # sphinx-gallery runs the script in its own folder, without __file__
    EXAMPLES = Path.cwd().parent

scene = dfem.load_scene(EXAMPLES / "direct_shear.toml", [
    "tessellation.edge_length=0.012",  # [m]
    "mesh.zone_size=6e-3",  # [m]
    "test.max_shear_displacement=1e-3",  # [m]
    "solver.threads=1",
    "output.vtu_every=0",
])

out = Path(tempfile.mkdtemp()) / "envelope"
table = dfem.envelope(scene, [0.5e6, 1.5e6], out, workers=1, progress=False)
for row in table["rows"]:
    print(f"normal stress {row['normal_stress'] * 1e-6:.1f} MPa: "
          f"peak shear stress {row['peak_shear_stress'] * 1e-6:.3f} MPa")

# %%
# The figure dfem wrote:

fig, ax = plt.subplots(figsize=(7, 5))
ax.imshow(plt.imread(out / "envelope.png"))
ax.set_axis_off()
fig.tight_layout()
plt.show()
