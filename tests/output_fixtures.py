"""A small run for the output tests: Voronoi blocks pulled apart until flaws break.

A 40 mm x 20 mm specimen, 8 mm Voronoi blocks zoned at 4 mm (gmsh), bottom fixed, top
sheared and pulled (0.08, 0.03) m/s, plus a free rigid square beside it (to check polygon cells).
"""

from __future__ import annotations

import numpy as np

from dfem.mechanics.materials import ElasticMaterial

ROCK = ElasticMaterial(young_modulus=4.5e9, poisson_ratio=0.2, density=1200.0)
FLAW = dict(normal_stiffness=4e12, shear_stiffness=2e12, cohesion=1.0e6,
            tensile_strength=0.5e6, friction_angle=30.0)
W, H = 0.04, 0.02  # specimen [m]


def build(steps: int = 600, *, seed: int = 2):
    """(model, state, contacts, solver, mesh) after ``steps`` steps of pulling."""
    from dfem import geometry
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact import ContactLaw, Contacts
    from dfem.mechanics.contact.driver import run_with_contacts
    from dfem.mechanics.solver import Solver
    from dfem.meshing.zoning import mesh_tessellation

    tess = geometry.tessellate(geometry.rectangle(W, H), 8e-3, iterations=20, seed=seed)
    mesh = mesh_tessellation(tess, 4e-3)
    b = ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    b.fix(lambda x, y: y < 1e-9, "xy")
    b.set_velocity(lambda x, y: y > H - 1e-9, x=0.08, y=0.03)
    body = b.add_rigid([(W + 0.01, 0.0), (W + 0.02, 0.0), (W + 0.02, 0.01), (W + 0.01, 0.01)],
                       density=2600.0)
    b.set_body_velocity(body, x=0.1, y=0.0, r=20.0)
    model = b.finalize()
    contacts = Contacts.build(model, [(mesh, r.start)], {"flaw": ContactLaw(name="flaw", **FLAW)})
    solver = Solver(model)
    state = model.state()
    if steps:
        run_with_contacts(solver, state, contacts, steps, chunk=200)
    return model, state, contacts, solver, mesh


if __name__ == "__main__":
    import time

    t0 = time.perf_counter()
    m, s, c, sv, mesh = build()
    print(f"{time.perf_counter() - t0:.2f} s; zones {m.zone_count}, blocks {m.block_count}, "
          f"contacts {c.count}, cracks {c.crack_counts()}, t = {s.time:.3g} s, "
          f"max |u| {np.abs(s.node_u(m)).max():.3g} m")
