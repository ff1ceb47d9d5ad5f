"""The front door: a script written against ``import dfem`` alone runs a lab test and a
hand-built model, and ``import dfem`` loads none of the heavy libraries."""

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _python(code: str, cwd) -> str:
    """Run ``code`` in a fresh interpreter (so nothing this test process imported counts)."""
    proc = subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd,
                          capture_output=True, text=True, timeout=600,
                          env={"PYTHONPATH": str(ROOT), "NUMBA_NUM_THREADS": "1",
                               "PATH": "/usr/bin:/bin", "HOME": str(Path.home())})
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


HEAVY = ("gmsh", "pyvista", "matplotlib", "meshio", "numba", "vtk", "skfem", "shapely",
         "scipy", "pydantic")


def test_import_dfem_is_light(tmp_path):
    out = _python(f"""
        import sys, json, dfem
        print(json.dumps(sorted(m for m in {HEAVY!r} if m in sys.modules)))
        print(dfem.__file__)
    """, tmp_path)
    loaded, path = out.splitlines()
    assert json.loads(loaded) == []
    assert Path(path).resolve() == ROOT / "dfem" / "__init__.py"


def test_every_public_name_resolves():
    import dfem

    for name in dfem.__all__:
        assert getattr(dfem, name) is not None, name
    assert set(dfem.__all__) <= set(dir(dfem))
    with pytest.raises(AttributeError):
        dfem.no_such_name  # noqa: B018


# a gmsh mesh of one's own: two unit-square blocks stacked in y (physical surfaces 1 and 2),
# the shared edge the physical curve "joint" (tag 3), the base's bottom the physical curve "base";
# 3 x 3 nodes per block (8 triangles each)
def _msh(path: Path) -> None:
    nodes, tris = [], []
    for blk in range(2):
        for j in range(3):
            for i in range(3):
                nodes.append((0.5 * i, 0.5 * (j + 2 * blk)))
    n = lambda blk, i, j: 9 * blk + 3 * j + i + 1  # noqa: E731 - gmsh tags start at 1
    for blk in range(2):
        for j in range(2):
            for i in range(2):
                a, b, c, d = n(blk, i, j), n(blk, i + 1, j), n(blk, i + 1, j + 1), n(blk, i, j + 1)
                tris += [(blk + 1, a, b, c), (blk + 1, a, c, d)]
    # the upper block's bottom row of nodes (a copy of the lower block's top row) is the
    # same place: gmsh writes a conforming mesh with shared nodes, so share them
    same = {n(1, i, 0): n(0, i, 2) for i in range(3)}
    tris = [(t[0], *(same.get(v, v) for v in t[1:])) for t in tris]
    lines = [(3, n(0, i, 2), n(0, i + 1, 2)) for i in range(2)]
    lines += [(4, n(0, i, 0), n(0, i + 1, 0)) for i in range(2)]
    used = sorted({v for t in tris for v in t[1:]})
    el = [f"{k + 1} 1 2 {p} {p} {a} {b}" for k, (p, a, b) in enumerate(lines)]
    el += [f"{len(lines) + k + 1} 2 2 {p} {p} {a} {b} {c}" for k, (p, a, b, c) in enumerate(tris)]
    text = ["$MeshFormat", "2.2 0 8", "$EndMeshFormat", "$PhysicalNames", "4",
            '2 1 "base_block"', '2 2 "top_block"', '1 3 "joint"', '1 4 "base"',
            "$EndPhysicalNames", "$Nodes", str(len(used))]
    text += [f"{v} {nodes[v - 1][0]} {nodes[v - 1][1]} 0" for v in used]
    text += ["$EndNodes", "$Elements", str(len(el)), *el, "$EndElements"]
    path.write_text("\n".join(text) + "\n")


SCRIPT = """
import json
import numpy as np
import dfem

# a lab test from a scene dict: a coarse UCS specimen, a few hundred cycles
scene = dfem.scene_from_dict({
    "specimen": {"shape": "rectangle", "width": 0.04, "height": 0.08},
    "tessellation": {"edge_length": 0.02, "iterations": 2, "seed": 1},
    "mesh": {"zone_size": 0.01},
    "materials": {"rock": {"young_modulus": 4.5e9, "poisson_ratio": 0.2, "density": 1200.0},
                  "flaw": {"cohesion": 1.2e6, "friction_angle": 37.0,
                           "tensile_strength": 1.1e6}},
    "test": {"kind": "ucs"},
    "solver": {"threads": 1},
})
lab = dfem.ucs.build(scene)
assert isinstance(lab, dfem.LabTest)
lab.max_steps = 300
res = dfem.run_test(lab)
ucs_steps = int(lab.state.step)

# a model built by hand: a deformable block resting on a fixed base across a joint, gravity
mesh = dfem.read_gmsh_blocks("blocks.msh")
b = dfem.ModelBuilder()
rock = dfem.ElasticMaterial(young_modulus=1e9, poisson_ratio=0.25, density=2000.0)
nodes = b.add_blocks(mesh, rock)
upper = np.flatnonzero(np.asarray(mesh.node_block()) == 1) + nodes.start
b.fix(b.nodes_where(lambda x, y: y < 1e-9), "xy")  # the base block's bottom edge
b.set_gravity((0.0, -9.81))
model = b.finalize()
law = dfem.ContactLaw(name="joint", normal_stiffness=1e11, shear_stiffness=1e11,
                      friction_angle=30.0)
contacts = dfem.Contacts.build(model, [(mesh, nodes.start)], {"joint": law},
                               joints={3: dfem.JointSpec(material="joint", aperture=0.0)})
solver = dfem.Solver(model)
state = model.state()
dfem.run_with_contacts(solver, state, contacts, 1500, chunk=500)
dy = float((state.node_x[upper, 1] - model.node_x0[upper, 1]).mean())
own, tgt = contacts.contact_block() == 1, contacts.target_block() == 1
joint_force = float(contacts.force[own, 1].sum() - contacts.force[tgt, 1].sum())
print(json.dumps({"ucs_steps": ucs_steps, "rows": len(lab.rows), "keys": sorted(res),
                  "contacts": int(contacts.count), "steps": int(state.step), "dy": dy,
                  "weight": float(model.node_mass[upper].sum() * 9.81),
                  "joint_force": joint_force}))
"""


def test_a_script_using_only_import_dfem(tmp_path):
    _msh(tmp_path / "blocks.msh")
    assert "from dfem" not in SCRIPT and "import dfem." not in SCRIPT
    r = json.loads(_python(SCRIPT, tmp_path).splitlines()[-1])
    assert r["ucs_steps"] == 300 and r["rows"] > 0 and "peak" in json.dumps(r["keys"])
    assert r["steps"] == 1500 and r["contacts"] > 0
    # the upper block settled onto the joint (it moved down, by far less than its size)
    assert -1e-3 < r["dy"] < 0.0
    # the joint carries the upper block's weight: the damped oscillation about it is below
    # 0.1 % from step 1,300 on (measured); 0.5 % leaves room for round-off across machines
    assert r["joint_force"] == pytest.approx(r["weight"], rel=5e-3)
    print(r)


def test_joint_specs_forms():
    import dfem
    from dfem.geometry import JointSegment
    from dfem.mechanics.contact import joint_specs

    J = dfem.JointSpec
    seg = JointSegment((0.0, 0.0), (1.0, 0.0), aperture=1e-4, material="rough")
    assert joint_specs([J("a", 1e-5), "b", {"aperture": 2e-5}, seg]) == [
        J("a", 1e-5), J("b", 0.0), J("joint", 2e-5), J("rough", 1e-4)]
    assert joint_specs({2: "b"}) == [J(), J(), J("b")]
    assert joint_specs(()) == [] and joint_specs(None) == []
    for bad, key in [([J("a", -1.0)], "joints.0.aperture"), (["a", {"aperture": "x"}],
                     "joints.1.aperture"), ([{"materal": "a"}], "joints.0"),
                     ([3.0], "joints.0"), ({-1: "a"}, "joints"),
                     ([{"material": 1}], "joints.0.material")]:
        with pytest.raises(dfem.DfemInputError) as e:
            joint_specs(bad)
        assert e.value.key == key, (bad, e.value)


def test_joint_spec_builds_the_contacts_a_stand_in_class_did():
    """``JointSpec`` gives exactly the contacts of any object with .material / .aperture."""
    import numpy as np
    from contact_fixtures import ROCK, stacked

    import dfem

    mesh = stacked(0.1, 0.1, 4, 2, joint=True, rows=3)
    b = dfem.ModelBuilder()
    r = b.add_blocks(mesh, ROCK)
    model = b.finalize()
    laws = {"joint": dfem.ContactLaw(name="joint"), "open": dfem.ContactLaw(name="open")}
    stand_in = [type("J", (), {"material": "joint", "aperture": 0.0})(),
                type("J", (), {"material": "open", "aperture": 1e-5})()]
    old = dfem.Contacts.build(model, [(mesh, r.start)], laws, joints=stand_in)
    new = dfem.Contacts.build(model, [(mesh, r.start)], laws,
                              joints=[dfem.JointSpec(), dfem.JointSpec("open", 1e-5)])
    assert old.count == new.count > 0
    for a, b_ in zip(old.kernel_args(), new.kernel_args(), strict=True):
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b_, equal_nan=True)
