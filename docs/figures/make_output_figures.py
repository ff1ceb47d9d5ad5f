"""Example pictures of docs/output.md: the paper's direct shear specimen torn apart.

``.venv/bin/python docs/figures/make_output_figures.py`` (about 20 s) writes into
docs/figures/: ``output_crack_map.png``, ``output_stress.png``, ``output_displacement.png``.

Not a direct shear test (that is ``dfem run examples/direct_shear.toml``): the specimen of
examples/direct_shear.toml with its bottom fixed and its top edge dragged right and up,
fast, so that flaws break in tension and shear within a few thousand steps.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def main() -> None:
    from dfem.io.render import write_run_pictures
    from dfem.labtests.base import contact_laws, elastic
    from dfem.mechanics.builder import ModelBuilder
    from dfem.mechanics.contact.driver import run_with_contacts
    from dfem.mechanics.solver import Solver
    from dfem.meshing.scene_mesh import mesh_scene
    from dfem.scene import load_scene

    scene = load_scene(ROOT / "examples/direct_shear.toml")
    meshed = mesh_scene(scene)
    h = scene.specimen.height
    b = ModelBuilder()
    r = b.add_blocks(meshed.mesh, elastic(scene))
    b.fix(lambda x, y: y < 1e-9, "xy")
    b.set_velocity(lambda x, y: y > h - 1e-9, x=0.6, y=0.15)
    model = b.finalize()
    from dfem.mechanics.contact import Contacts

    contacts = Contacts.build(model, [(meshed.mesh, r.start)], contact_laws(scene),
                              joints=meshed.tessellation.joints)
    solver = Solver(model)
    state = model.state()
    run_with_contacts(solver, state, contacts, 4000, chunk=1000)
    print(f"{contacts.crack_counts()} cracks at t = {state.time * 1e3:.3f} ms")
    with tempfile.TemporaryDirectory() as tmp:
        out = write_run_pictures(tmp, model, state, contacts, None, "none",
                                 title="direct shear specimen, top dragged right and up")
        for name in ("crack_map.png", "stress.png", "displacement.png"):
            shutil.copy(out[name], HERE / f"output_{name}")
            print("wrote", HERE / f"output_{name}")


if __name__ == "__main__":
    main()
