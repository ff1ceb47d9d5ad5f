"""
A model built by hand: a block sliding down an incline
======================================================

A deformable block (triangular zones) rests on a rigid base; the contact between them is a
frictional joint with friction angle 30 degrees. The incline is made by tilting gravity by
40 degrees, steeper than the friction angle, so the block slides, and a rigid block would
slide with the acceleration

.. math:: a = g\\,(\\sin\\theta - \\cos\\theta\\,\\tan\\phi).

Everything comes from ``import dfem``: :class:`dfem.BlockMesh` for the block's zones,
:class:`dfem.ModelBuilder` for the model (deformable and rigid blocks, gravity, fixed
base), :class:`dfem.ContactLaw` and :class:`dfem.Contacts` for the joint, and
:class:`dfem.Solver` with :func:`dfem.run_with_contacts` for the explicit run.
"""

import math

import matplotlib.pyplot as plt
import numpy as np

import dfem

G = 9.81  # [m/s^2]
THETA, PHI = 40.0, 30.0  # incline and joint friction angle [deg]
W, H = 0.1, 0.05  # the block [m]
ROCK = dfem.ElasticMaterial(young_modulus=4.5e9, poisson_ratio=0.2, density=1200.0)
JOINT = dfem.ContactLaw(name="joint", normal_stiffness=1e10, shear_stiffness=5e9,
                        friction_angle=PHI)

# %%
# The block's zones: a structured triangulation of the rectangle, 4 x 2 cells of two
# triangles each, standing on the base at y = 0.

nx, ny = 4, 2
xs, ys = np.meshgrid(np.linspace(0.0, W, nx + 1), np.linspace(0.0, H, ny + 1))
points = np.column_stack([xs.ravel(), ys.ravel()])
idx = np.arange(points.shape[0]).reshape(ny + 1, nx + 1)
triangles = []
for j in range(ny):
    for i in range(nx):
        a, b, c, d = idx[j, i], idx[j, i + 1], idx[j + 1, i + 1], idx[j + 1, i]
        triangles += [(a, b, c), (a, c, d)]
block = dfem.BlockMesh.from_blocks([(points, np.array(triangles))])


def build(gravity):
    """The model: the deformable block on a rigid base 0.5 m long, fixed."""
    b = dfem.ModelBuilder()
    nodes = b.add_blocks(block, ROCK)
    base = b.add_rigid([(-0.05, -0.05), (0.45, -0.05), (0.45, 0.0), (-0.05, 0.0)],
                       density=2600.0)
    b.fix_body(base)
    b.set_gravity(gravity)
    return b.finalize(), np.arange(nodes.start, nodes.stop), base


# %%
# First the block settles under the normal component of gravity alone, with the solver's
# local damping; then gravity is tilted and the block runs undamped. The contacts come
# from detection (the block touches the base); every new contact with the base body takes
# the joint's material.

t = math.radians(THETA)
settle, up, base = build((0.0, -G * math.cos(t)))
contacts = dfem.Contacts.build(settle, [], {"joint": JOINT}, body_material={base: "joint"})
state = settle.state()
dfem.run_with_contacts(dfem.Solver(settle), state, contacts, 10_000, chunk=5_000)

model, up, _ = build((G * math.sin(t), -G * math.cos(t)))
solver = dfem.Solver(model, damping="none")
mass = np.asarray(model.node_mass)[up]
rows = []
dfem.run_with_contacts(solver, state, contacts, 30_000, chunk=100, callback=lambda s: rows.append(
    (s.time, float((mass * s.node_v[up, 0]).sum() / mass.sum()))))
time, velocity = np.array(rows).T

# %%
# The acceleration is the slope of the block's mean velocity against time (the first
# fifth left out: the start of sliding).

late = time > time[0] + 0.2 * (time[-1] - time[0])
a_dfem = np.polyfit(time[late], velocity[late], 1)[0]
a_rigid = G * (math.sin(t) - math.cos(t) * math.tan(math.radians(PHI)))
print(f"acceleration: dfem {a_dfem:.4f} m/s^2, rigid-block theory {a_rigid:.4f} m/s^2, "
      f"error {a_dfem / a_rigid - 1:+.2%}")

fig, ax = plt.subplots(figsize=(6, 4))
ax.plot(time - time[0], velocity, label="dfem: mean velocity of the block")
ax.plot(time - time[0], velocity[0] + a_rigid * (time - time[0]), "k--",
        label=f"rigid block, a = {a_rigid:.3f} m/s$^2$")
ax.set_xlabel("time after tilting [s]")
ax.set_ylabel("velocity down the incline [m/s]")
ax.legend()
fig.tight_layout()
plt.show()
