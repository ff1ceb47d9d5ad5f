"""The seed paper's studies as dfem scenes: the paper's statements, the stresses and the
example scenes the studies start from, and the numerical settings they run with."""

from __future__ import annotations

from pathlib import Path

from dfem.labtests.direct_shear import max_shear_displacement
from dfem.scene import load_scene

PAPER = {
    "ucs": "Figure 8: at cohesion of 1.2 MPa the unconfined compressive strength was"
    " approximately equal to the UCS of the laboratory sample (4.1 MPa).",
    "open_joints": "Figure 10: the UDEC-DM results agree with Lajtai's direct shear tests on"
    " plaster with open joints; the approach captures the nonlinear failure envelope.",
    "closed_joints": "Figure 11: close agreement with the tests on closed joints; more data"
    " points are needed to explain a small discrepancy, the trend agrees.",
    "persistence": "Figures 13-14: as the joints get longer the rock becomes weaker in shear;"
    " at k = 1.0 the strength is controlled by the basic friction angle (30 degrees); at high"
    " normal stress the normalised strength of partially jointed rock approaches the"
    " frictional strength.",
    "tensile_strength": "Figure 15: nonlinear envelopes; the model captures the tensile strength"
    " effect (the 1.0 MPa envelope above the 0.5 MPa one at low normal stress).",
    "block_size": "Figure 16: within 5 to 11 mm edge lengths the scale effect was minimal; the"
    " envelopes of the four models were reasonably close.",
}

FULL_STRESSES = (0.3e6, 0.9e6, 1.5e6, 2.1e6, 2.4e6)
QUICK_STRESSES = (0.6e6, 2.0e6)


#: the scene files the studies start from (the source checkout's examples/)
EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _base(quick: bool) -> list[str]:
    if not (EXAMPLES / "direct_shear.toml").exists():  # pragma: no cover - installed package
        raise FileNotFoundError("dfem paper needs the examples/ scene files of the checkout")
    sets = ["output.vtu_every=0"]
    if quick:
        sets += [
            "tessellation.edge_length=0.012",
            "mesh.zone_size=0.006",
            "test.max_shear_displacement=3e-4",
            "output.history_every=500",
        ]
    return sets


def _ds(sets: list[str]):
    return load_scene(EXAMPLES / "direct_shear.toml", sets)


def _ucs_scene(sets: list[str]):
    return load_scene(EXAMPLES / "ucs.toml", sets)


SERIES_30 = [  # section 6-8 properties: flaws and joints at 30 degrees, flaw T = 1.0 MPa
    "materials.flaw.friction_angle=30.0",
    "materials.flaw.tensile_strength=1.0e6",
    "materials.joint.friction_angle=30.0",
    "materials.joint.cohesion=0.0",
    "materials.joint.tensile_strength=0.0",
]


DS_STUDIES = ("open_joints", "closed_joints", "persistence", "tensile_strength", "block_size")


def ucs_sets(sets: list[str]) -> list[str]:
    """The user's ``dfem paper --set`` keys that reach the UCS calibration: all but those
    under ``test.``, which belong to the direct shear scenes."""
    return [x for x in sets if not x.strip().startswith("test.")]


def settings(sets: list[str] | None = None) -> dict:
    """The example scenes' numerical settings that the studies run with, after the user's
    ``sets`` (``dfem paper --set``; keys under ``test.`` reach the direct shear scene only),
    recorded in results.json when the run starts, so the report states what ran, not what
    the example scenes say when the report is written."""
    sets = list(sets or [])
    ds = _ds(sets)
    ucs = _ucs_scene(ucs_sets(sets))
    return {
        "direct_shear_zone_size": ds.mesh.zone_size,
        "direct_shear_velocity": ds.test.shear_velocity,
        "direct_shear_velocity_reference_stress": ds.test.shear_velocity_reference_stress,
        "direct_shear_velocity_exponent": ds.test.shear_velocity_exponent,
        "direct_shear_max_shear_displacement": max_shear_displacement(ds),
        "ucs_zone_size": ucs.mesh.zone_size,
        "ucs_platen_velocity": ucs.test.platen_velocity,
        "ucs_approach_velocity": ucs.test.approach_velocity,
        "lloyd_iterations": ds.tessellation.iterations,
        "mass_scaling": ds.solver.mass_scaling,
    }
