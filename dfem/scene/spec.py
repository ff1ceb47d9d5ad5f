"""Scene files: TOML, validated with pydantic, immutable once loaded.

The keys are the contract of ``shared/design/scene-format.md`` (version 1); this module adds
keys but never renames or re-means them. Units are SI (m, Pa, kg, s) and angles in degrees.

Every mistake becomes one :class:`~dfem.errors.DfemInputError` whose message names the
dotted key, the value and what is allowed; unknown keys get a "did you mean" hint.
Scene files are data only: nothing in them is executed or unpickled.
"""

from __future__ import annotations

import copy
import difflib
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)

from dfem.errors import DfemInputError
from dfem.scene.slope_keys import SlopeSpec
from dfem.scene.softening_keys import check_softening

Pos = Annotated[float, Field(gt=0.0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0.0, allow_inf_nan=False)]
Real = Annotated[float, Field(allow_inf_nan=False)]
Point = tuple[Real, Real]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Specimen(_Strict):
    """The specimen outline (``[specimen]``)."""

    shape: Literal["rectangle", "disc", "polygon"] = "rectangle"
    width: Pos | None = None  #: rectangle width [m]
    height: Pos | None = None  #: rectangle height [m]
    diameter: Pos | None = None  #: disc diameter [m]
    vertices: list[Point] | None = None  #: polygon corners [m], counter-clockwise
    thickness: Pos = 1.0  #: out-of-plane thickness [m]

    @model_validator(mode="after")
    def _shape_keys(self):
        need = {"rectangle": ("width", "height"), "disc": ("diameter",), "polygon": ("vertices",)}
        for k in need[self.shape]:
            if getattr(self, k) is None:
                raise DfemInputError(
                    f"specimen.{k}", None, f"required when specimen.shape = {self.shape!r}"
                )
        return self


class TessellationSpec(_Strict):
    """How the specimen is cut into blocks (``[tessellation]``)."""

    #: "voronoi" = convex Voronoi polygons; "trigon" = triangles (docs/tessellation.md,
    #: "Trigon"); "none" = one block per region between joints
    kind: Literal["voronoi", "trigon", "none"] = "voronoi"
    edge_length: Pos = 7.0e-3  #: requested mean polygon edge length [m]
    iterations: Annotated[int, Field(ge=0, le=10000)] = 100  #: relaxation iterations
    seed: Annotated[int, Field(ge=0)] = 1
    region: list[Point] | None = None  #: tessellate only inside this polygon [m]
    #: full width [m] of a horizontal Voronoi band centred on the shear plane
    #: (``test.shear_plane_y``, default mid-height); outside it the specimen is whole blocks.
    #: None = Voronoi in the whole specimen. The band model of docs/performance.md.
    band_width: Pos | None = None
    #: outside the band: "voronoi" (the default with a band) = the Voronoi blocks and their
    #: flaws kept, zoned by mesh.outer_zone_size (default 4 x mesh.zone_size); "whole" = merged
    #: into whole elastic blocks (faster, but 9-19 % off the full model's peak); "coarse" =
    #: merged into coarser bonded blocks of about tessellation.outer_edge_length; "rigid" =
    #: the Voronoi blocks and their flaws kept, each block a rigid body (no zones)
    outer: Literal["whole", "voronoi", "coarse", "rigid"] | None = None
    #: mean edge length [m] of the coarse blocks outside the band (outer = "coarse" only;
    #: default 2 x edge_length)
    outer_edge_length: Pos | None = None


class _JointBase(_Strict):
    aperture: NonNeg = 0.0  #: 0 = closed joint, > 0 = open joint with this gap [m]
    material: str = "joint"  #: name of the [materials.*] contact law


class NonPersistentJoint(_JointBase):
    kind: Literal["nonpersistent"]
    y: Real | None = None  #: height of the joint line [m]; default mid-height
    angle: Annotated[float, Field(gt=-90.0, lt=90.0)] = 0.0  #: tilt of the line [deg]
    persistence: Annotated[float, Field(ge=0.0, le=1.0)] = 0.5  #: k
    bridges: Annotated[int, Field(ge=1, le=100)] = 1  #: intact rock bridges on the line
    #: the bridges cut along the line as contacts of this [materials.*] law ("flaw": a
    #: straight intact path through each bridge); None = the tessellation's own blocks
    bridge_material: str | None = None


class SegmentJoint(_JointBase):
    kind: Literal["segment"]
    start: Point
    end: Point


class JointSet(_JointBase):
    kind: Literal["set"]
    dip: Annotated[float, Field(ge=-90.0, le=90.0)]  #: [deg] from horizontal
    spacing: Pos  #: perpendicular spacing [m]
    trace_length: Pos | None = None  #: omit for persistent joints [m]
    bridge_length: NonNeg | None = None  #: [m]
    offset: Real = 0.0  #: shift of the set normal to itself [m]


JointSpec = NonPersistentJoint | SegmentJoint | JointSet
_JOINT_KINDS = {"nonpersistent": NonPersistentJoint, "segment": SegmentJoint, "set": JointSet}


class MeshSpec(_Strict):
    zone_size: Pos = 2.5e-3  #: target triangle size inside blocks [m]
    #: target triangle size [m] in the blocks outside tessellation.band_width / region
    #: (graded from zone_size at the band outline); None = zone_size everywhere
    outer_zone_size: Pos | None = None
    #: band model only: growth of the target triangle size inside the band with the
    #: distance d [m] of a block corner from the box gap (d = |y - shear plane| - gap / 2,
    #: 0 inside the gap): zone_size + grading x d, at most the outer zone size [m/m]; 0 or
    #: None = zone_size throughout the band
    grading: NonNeg | None = None
    algorithm: Literal["frontal-delaunay", "delaunay"] = "frontal-delaunay"


class ElasticMaterial(_Strict):
    """Block material: linear elastic, isotropic (Hooke's law)."""

    young_modulus: Pos  #: [Pa]
    poisson_ratio: Annotated[float, Field(gt=-1.0, lt=0.5)]
    density: Pos  #: [kg/m^3]
    plane: Literal["strain", "stress"] = "strain"


Stiffness = Pos | Literal["auto"]


class ContactMaterial(_Strict):
    """Contact law of flaws and joints: Coulomb slip with tension cutoff (Eqs. 1-5)."""

    normal_stiffness: Stiffness = "auto"  #: [Pa/m] or "auto" = Eq. (7)
    shear_stiffness: Stiffness = "auto"  #: [Pa/m] or "auto" (= normal stiffness)
    stiffness_factor: Pos = 1.0  #: multiplies "auto" stiffness
    cohesion: NonNeg = 0.0  #: [Pa]
    friction_angle: Annotated[float, Field(ge=0.0, lt=90.0)] = 30.0  #: [deg]
    tensile_strength: NonNeg = 0.0  #: [Pa]
    residual_friction_angle: Annotated[float, Field(ge=0.0, lt=90.0)] | None = None
    #: "brittle": c = T = 0 at once when a bond fails; "linear": T and c fall linearly to
    #: zero with the inelastic opening / slip, spending the fracture energies below
    #: (docs/theory.md, "Displacement softening of the bonds")
    softening: Literal["brittle", "linear"] = "brittle"
    fracture_energy_tension: Pos | None = None  #: G_I [J/m^2], softening = "linear"
    fracture_energy_shear: Pos | None = None  #: G_II [J/m^2], softening = "linear"


class TestSpec(_Strict):
    #: "slope": a rock slope under gravity, its keys in [slope] (dfem.slope_keys)
    kind: Literal["direct_shear", "ucs", "biaxial", "brazilian", "slope", "none"] = \
        "direct_shear"
    normal_stress: NonNeg = 1.0e6  #: direct shear [Pa]
    normal_stiffness: NonNeg | None = None  #: constant normal stiffness option [Pa/m]
    shear_velocity: Pos = 0.02  #: [m/s]
    #: [Pa]; when set, the box moves at shear_velocity * sqrt(normal_stress / this): the
    #: same inertial number at every normal stress (docs/labtests.md, "Quasi-static loading")
    shear_velocity_reference_stress: Pos | None = None
    #: with shear_velocity_reference_stress only: the velocity goes as (normal_stress /
    #: it) to this power; None = 0.5, the same inertial number at every normal stress
    shear_velocity_exponent: (
        Annotated[float, Field(gt=0.0, le=2.0, allow_inf_nan=False)] | None
    ) = None
    #: direct shear [m]: the run stops here if no peak (dfem.labtests.peak) stopped it
    #: before; None = 10 % of the specimen width
    max_shear_displacement: Pos | None = None
    #: direct shear [m]: a residual plateau is the shear stress staying within 2 % of its
    #: maximum over this much shear displacement; it confirms a peak as a post-peak drop does
    plateau_length: Pos = 1.0e-3
    shear_plane_y: Real | None = None  #: [m]; default mid-height
    #: direct shear [m]: the gap between the lower and the upper box, centred on the shear
    #: plane; None = 10 % of the specimen height
    box_gap: Pos | None = None
    #: direct shear: "platen" = a rigid top platen servo-held at normal_stress, kept from
    #: rotating; "tilting_platen" = the same platen free to rotate (a seated platen: the
    #: normal force's line of action stays at the platen's centre); "traction" =
    #: normal_stress as a dead load on the specimen's top, free to deform and tilt
    normal_loading: Literal["platen", "tilting_platen", "traction"] = "platen"
    #: direct shear: "fixed_walls" = the upper box walls are driven horizontally and held
    #: vertically (the specimen dilates by sliding up along them); "rising" = they also
    #: follow the top (the platen, or the traction-loaded top edge) vertically, as the
    #: upper box of a real shear box rises with the specimen under the normal load
    shear_box: Literal["fixed_walls", "rising"] = "fixed_walls"
    platen_velocity: Pos = 0.02  #: ucs / brazilian [m/s]
    #: ucs [m/s]: the platen's velocity until the first flaw fails (the elastic stage,
    #: whose answer does not depend on the rate); it then slows to platen_velocity
    #: over 2,000 steps. None = platen_velocity throughout
    approach_velocity: Pos | None = None
    #: ucs / brazilian: friction of the platen contacts [deg]; 0 = smooth platens (ends free
    #: to expand, as a velocity applied to the end gridpoints in UDEC)
    platen_friction_angle: Annotated[float, Field(ge=0.0, lt=90.0)] = 0.0
    #: stop once the stress has stayed below this fraction of its peak (direct shear: for
    #: a tenth of plateau_length); None = 0.95 for direct_shear (a 5 % drop confirms the
    #: peak), 0.7 for ucs, biaxial (on the deviator) and brazilian
    stop_post_peak: Annotated[float, Field(gt=0.0, lt=1.0)] | None = None
    #: biaxial [Pa]: the lateral stress sigma_3, a follower pressure on both sides of the
    #: specimen (a flexible membrane), brought on with the same stress on the ends first
    confining_stress: NonNeg = 0.0
    #: biaxial: the run stops at this axial strain if no post-peak stop came first (a
    #: confined specimen may harden without a peak); None = 0.10, the UCS's cap
    max_axial_strain: Annotated[float, Field(gt=0.0, le=0.5, allow_inf_nan=False)] | None = None

    @model_validator(mode="after")
    def _confinement(self):
        if self.confining_stress > 0.0 and self.kind != "biaxial":
            raise DfemInputError(
                "test.confining_stress", self.confining_stress,
                f'acts only with test.kind = "biaxial" (this test is {self.kind!r}); '
                "remove it, or run the biaxial test",
            )
        if self.box_gap is not None and self.kind != "direct_shear":
            raise DfemInputError(
                "test.box_gap", self.box_gap,
                f'acts only with test.kind = "direct_shear" (this test is {self.kind!r}); '
                "remove it",
            )
        if self.max_axial_strain is not None and self.kind != "biaxial":
            raise DfemInputError(
                "test.max_axial_strain", self.max_axial_strain,
                f'acts only with test.kind = "biaxial" (this test is {self.kind!r}; the '
                "UCS stops at 10 % axial strain); remove it",
            )
        return self

    @model_validator(mode="after")
    def _velocity_scaling(self):
        scaled = self.shear_velocity_reference_stress is not None
        if self.shear_velocity_exponent is not None and not scaled:
            raise DfemInputError(
                "test.shear_velocity_exponent", self.shear_velocity_exponent,
                "acts only with test.shear_velocity_reference_stress set (the stress the "
                "velocity is scaled from); set that too, or remove the exponent",
            )
        return self


class SolverSpec(_Strict):
    damping: Literal["local", "viscous", "none"] = "local"
    damping_coefficient: Annotated[float, Field(ge=0.0, lt=1.0)] = 0.8
    time_step_safety: Annotated[float, Field(gt=0.0, le=1.0)] = 0.8
    mass_scaling: bool = False
    #: with mass_scaling: the step is the one of the node at this quantile of the node
    #: steps; only the nodes with shorter steps get heavier (lab tests)
    mass_scaling_quantile: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5
    #: how a contact point's force integrates the traction along the block boundary:
    #: "lumped" (its own traction times its tributary length, the trapezoid rule) or
    #: "consistent" (linear between neighbouring points: exact for a linear gap, so a
    #: flaw's rotation stiffness does not depend on how finely the zones sample it), or
    #: "coarse" (the default: consistent only on the boundary segments longer than 1.25 x
    #: mesh.zone_size, where mesh.outer_zone_size or mesh.grading coarsened the zones;
    #: lumped elsewhere, so a uniform mesh, whose segments gmsh keeps at about zone_size
    #: at most, runs exactly as "lumped"; the band model needs it, docs/performance.md)
    contact_integration: Literal["lumped", "consistent", "coarse"] = "coarse"
    #: when a touching contact gains, at a contact rebuild, a side no touching contact
    #: carried: "gradual" (the default: the contact keeps its force and the gained length
    #: takes up its load over about 2,000 steps, as UDEC's incremental contact forces keep
    #: theirs) or "immediate" (the gained length carries its share of the overlap at once:
    #: a persistent joint then reads up to 4 % over its friction line; docs/setups.md)
    contact_gain: Literal["immediate", "gradual"] = "gradual"
    threads: Annotated[int, Field(ge=0, le=256)] = 0


class OutputSpec(_Strict):
    vtu_every: Annotated[int, Field(ge=0)] = 2000
    history_every: Annotated[int, Field(ge=1)] = 100


def _default_materials() -> dict:
    return {
        "rock": {"young_modulus": 4.5e9, "poisson_ratio": 0.2, "density": 1200.0},
        "flaw": {
            "normal_stiffness": 40e9,
            "shear_stiffness": 20e9,
            "cohesion": 1.2e6,
            "friction_angle": 37.0,
            "tensile_strength": 1.1e6,
        },
        "joint": {
            "normal_stiffness": 40e9,
            "shear_stiffness": 20e9,
            "cohesion": 0.0,
            "friction_angle": 30.0,
            "tensile_strength": 0.0,
        },
    }


class Scene(_Strict):
    """A whole validated scene: one virtual experiment.

    Build it with :func:`dfem.load_scene` or :func:`dfem.scene_from_dict`; each table is
    validated on construction (pydantic), with SI units throughout. The keys, units and
    defaults of every table are in the scene contract (docs/scene-format.md).

    Parameters
    ----------
    title : str
        Shown on the pictures and in ``result.json``.
    specimen : Specimen
        The ``[specimen]`` table: shape (rectangle, disc or polygon) and size [m].
    tessellation : TessellationSpec
        The ``[tessellation]`` table: Voronoi or Trigon blocks, edge length [m], seed.
    joints : list of NonPersistentJoint, SegmentJoint or JointSet
        The ``[[joints]]`` array: joints cut through the blocks.
    mesh : MeshSpec
        The ``[mesh]`` table: the zone size [m] of the blocks' triangular zones.
    materials : dict of str to ElasticMaterial or ContactMaterial
        The ``[materials.<name>]`` tables: the rock [Pa, kg/m^3] and the contact
        materials (``flaw``, joints) [Pa/m, Pa, deg].
    test : TestSpec
        The ``[test]`` table: which laboratory test and its loading [Pa, m/s, m].
    solver : SolverSpec
        The ``[solver]`` table: damping, time-step safety, mass scaling, threads.
    output : OutputSpec
        The ``[output]`` table: how often VTU frames and history rows are written [steps].
    slope : SlopeSpec or None
        The ``[slope]`` table of a ``test.kind = "slope"`` scene: the profile [m, deg],
        gravity [m/s^2], the far-field zone [m] and the procedure (strength reduction or
        tensile degradation) with its tolerances; None for the laboratory tests.
    """

    title: str = ""
    specimen: Specimen = Specimen(width=0.10, height=0.05)
    tessellation: TessellationSpec = TessellationSpec()
    joints: list[JointSpec] = []
    mesh: MeshSpec = MeshSpec()
    materials: dict[str, ElasticMaterial | ContactMaterial] = Field(
        default_factory=_default_materials, validate_default=True
    )
    test: TestSpec = TestSpec()
    solver: SolverSpec = SolverSpec()
    output: OutputSpec = OutputSpec()
    #: [slope] of test.kind = "slope" (None otherwise: dfem.slope_keys)
    slope: SlopeSpec | None = None

    @field_validator("joints", mode="before")
    @classmethod
    def _joint_kinds(cls, v):
        if not isinstance(v, list):
            raise DfemInputError("joints", v, "must be an array of tables ([[joints]])")
        out = []
        for i, j in enumerate(v):
            if not isinstance(j, dict):
                raise DfemInputError(f"joints.{i}", j, "must be a table")
            kind = j.get("kind")
            if kind not in _JOINT_KINDS:
                raise DfemInputError(
                    f"joints.{i}.kind", kind, f"must be one of {sorted(_JOINT_KINDS)}"
                )
            out.append(_validate(_JOINT_KINDS[kind], j, f"joints.{i}"))
        return out

    @field_validator("materials", mode="before")
    @classmethod
    def _material_kinds(cls, v):
        if not isinstance(v, dict):
            raise DfemInputError("materials", v, "must be a table of [materials.NAME]")
        merged = _default_materials()
        out = {}
        for name, m in v.items():
            if not isinstance(m, dict):
                raise DfemInputError(f"materials.{name}", m, "must be a table")
            elastic = "young_modulus" in m or (name == "rock" and not _looks_contact(m))
            base = merged.get(name, {}) if _same_kind(merged.get(name), elastic) else {}
            data = {**base, **m}
            cls_ = ElasticMaterial if elastic else ContactMaterial
            out[name] = _validate(cls_, data, f"materials.{name}")
        for name, m in merged.items():
            if name not in out:
                out[name] = _validate(
                    ElasticMaterial if "young_modulus" in m else ContactMaterial,
                    m,
                    f"materials.{name}",
                )
        return out

    @model_validator(mode="after")
    def _cross_checks(self):
        laws = [k for k, m in self.materials.items() if isinstance(m, ContactMaterial)]
        for i, j in enumerate(self.joints):
            # the joint's own law, and a non-persistent joint's bridges' law when given
            for field in ("material", "bridge_material"):
                name = getattr(j, field, None)
                if name is not None and name not in laws:
                    raise DfemInputError(
                        f"joints.{i}.{field}", name, f"must name a contact material: {laws}"
                    )
        if not isinstance(self.materials.get("rock"), ElasticMaterial):
            raise DfemInputError(
                "materials.rock", None, "the block material must have young_modulus etc."
            )
        if not isinstance(self.materials.get("flaw"), ContactMaterial):
            raise DfemInputError("materials.flaw", None, "the flaw contact law is required")
        for name, m in self.materials.items():
            if isinstance(m, ContactMaterial):
                check_softening(f"materials.{name}", m)
        if self.slope is not None and self.test.kind != "slope":
            raise DfemInputError("slope", "[slope]", f'acts only with test.kind = "slope" '
                                 f"(this test is {self.test.kind!r}); remove the section")
        return self

    @property
    def rock(self) -> ElasticMaterial:
        return self.materials["rock"]

    @property
    def flaw(self) -> ContactMaterial:
        return self.materials["flaw"]

    def to_dict(self) -> dict:
        """Plain data (JSON/TOML serialisable), with every default filled in."""
        return self.model_dump(mode="json", exclude_none=True)

    def with_overrides(self, sets: list[str] | dict) -> Scene:
        """A copy with ``--set``-style dotted overrides applied and validated again."""
        data = self.model_dump(mode="python", exclude_none=True)
        return scene_from_dict(apply_overrides(data, sets))


def _looks_contact(m: dict) -> bool:
    return any(k in m for k in ContactMaterial.model_fields)


def _same_kind(m: dict | None, elastic: bool) -> bool:
    return m is not None and (("young_modulus" in m) == elastic)


def _validate(cls, data, prefix: str):
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        raise _as_input_error(exc, cls, prefix) from None


def _as_input_error(exc: ValidationError, cls, prefix: str = "") -> DfemInputError:
    err = exc.errors(include_url=False)[0]
    loc = [str(p) for p in err["loc"]]
    # pydantic puts union member names in loc for dict-of-union fields; drop them
    kept = [p for p in loc if p.isdigit() or (p.isidentifier() and not p[:1].isupper())]
    union = len(kept) < len(loc)
    loc = kept
    key = ".".join([prefix] + loc if prefix else loc) or prefix or "scene"
    ctx = err.get("ctx") or {}
    inner = ctx.get("error")
    if isinstance(inner, DfemInputError):
        return inner
    value = err.get("input")
    if err["type"] == "extra_forbidden":
        model = _model_at(cls, loc[:-1])
        known = list(model.model_fields) if model is not None else []
        hint = difflib.get_close_matches(loc[-1], known, n=1)
        allowed = "unknown key" + (f"; did you mean {hint[0]!r}?" if hint else "")
        allowed += f" (known keys: {', '.join(known)})" if known else ""
        return DfemInputError(key, value, allowed)
    if err["type"] == "missing":
        return DfemInputError(key, None, "is required")
    if union and loc and loc[-1] in ("normal_stiffness", "shear_stiffness"):
        return DfemInputError(key, value, 'must be a number > 0 [Pa/m] or "auto" (Eq. 7)')
    return DfemInputError(key, value, _allowed_text(err))


def _allowed_text(err: dict) -> str:
    ctx = err.get("ctx") or {}
    t = err["type"]
    if t == "greater_than":
        return f"must be > {ctx['gt']}"
    if t == "greater_than_equal":
        return f"must be >= {ctx['ge']}"
    if t == "less_than":
        return f"must be < {ctx['lt']}"
    if t == "less_than_equal":
        return f"must be <= {ctx['le']}"
    if t == "literal_error":
        return f"must be one of {ctx.get('expected')}"
    if t == "finite_number":
        return "must be a finite number"
    return err["msg"][:1].lower() + err["msg"][1:]


def _model_at(cls, loc: list[str]):
    model = cls
    for p in loc:
        if p.isdigit():
            continue
        f = getattr(model, "model_fields", {}).get(p)
        if f is None:
            return None
        ann = f.annotation
        sub = _first_model(ann)
        if sub is None:
            return None
        model = sub
    return model


def _first_model(ann):
    import typing

    if isinstance(ann, type) and issubclass(ann, BaseModel):
        return ann
    for a in typing.get_args(ann):
        m = _first_model(a)
        if m is not None:
            return m
    return None


def scene_from_dict(data: dict) -> Scene:
    """Validate plain data (the tables of a scene file) into a Scene.

    Parameters
    ----------
    data : dict
        The scene's tables, as ``tomllib`` reads a scene file: ``{"specimen": {...},
        "test": {...}, ...}``; values in SI units (docs/scene-format.md).

    Returns
    -------
    Scene
        The validated scene.

    Raises
    ------
    DfemInputError
        For an unknown key or a value out of its range; the message names the key.
    """
    if not isinstance(data, dict):
        raise DfemInputError("scene", type(data).__name__, "must be a table of keys")
    try:
        return Scene.model_validate(data)
    except DfemInputError:
        raise
    except ValidationError as exc:
        raise _as_input_error(exc, Scene) from None


def scene_fingerprint(scene: Scene) -> str:
    """SHA-256 of the scene's canonical JSON (every key, defaults filled in): two runs with
    the same fingerprint and dfem version ran the same input. Written to ``result.json``
    (``scene_sha256``) so that sweeps can reuse finished runs (``--reuse``)."""
    import hashlib
    import json

    data = scene.model_dump(mode="json")
    if data.get("slope") is None:  # a scene without [slope] hashes as before the section
        data.pop("slope", None)
    elif data["slope"].get("profile") is None:  # and one without slope.profile before that
        data["slope"].pop("profile", None)
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def load_scene(path: str | Path, sets: list[str] | dict | None = None) -> Scene:
    """Read a TOML scene file, apply overrides, and validate it.

    Parameters
    ----------
    path : str or Path
        The scene file (the keys, units and defaults are in the scene contract,
        docs/scene-format.md).
    sets : list of str, dict or None
        Overrides applied before validation, as ``dfem run --set``: strings
        ``"KEY=VALUE"`` (e.g. ``"mesh.zone_size=5e-3"``, the value in TOML syntax) or a
        dict ``{KEY: value}``; ``null`` restores a key's default.

    Returns
    -------
    Scene
        The validated scene.

    Raises
    ------
    DfemInputError
        For a file that cannot be read or is not TOML, an unknown key, or a value out of its
        range; the message names the key.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DfemInputError("scene", str(path), f"cannot be read ({exc.strerror})") from None
    try:
        text = raw.decode("utf-8")
        data = tomllib.loads(text)
    except UnicodeDecodeError:
        raise DfemInputError("scene", str(path), "must be a UTF-8 TOML text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise DfemInputError("scene", str(path), f"is not valid TOML: {exc}") from None
    if sets:
        data = apply_overrides(data, sets)
    return scene_from_dict(data)


def parse_value(text: str) -> Any:
    """A ``--set`` value: TOML syntax (numbers, booleans, arrays, strings), else a bare string."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


#: the ``--set`` value that removes a key (TOML has no null): its default applies
UNSET = "null"


def apply_overrides(data: dict, sets: list[str] | dict) -> dict:
    """Apply dotted-key overrides (``["test.normal_stress=2e6", "joints.0.persistence=0.7"]``).

    ``KEY=null`` (a dict value None) removes the key, as if the scene did not give it, so
    that its default applies (``test.shear_velocity_reference_stress=null``: a constant
    velocity)."""
    data = copy.deepcopy(data)
    items = sets.items() if isinstance(sets, dict) else [_split_set(s) for s in sets]
    for key, value in items:
        if isinstance(value, str) and not isinstance(sets, dict):
            value = None if value.strip() == UNSET else parse_value(value)
        parts = key.split(".")
        node = data
        for i, p in enumerate(parts[:-1]):
            where = ".".join(parts[: i + 1])
            if isinstance(node, list):
                if not p.isdigit() or int(p) >= len(node):
                    raise DfemInputError(where, p, f"must be an index below {len(node)}")
                node = node[int(p)]
            else:
                node = node.setdefault(p, {})
            if not isinstance(node, dict | list):
                raise DfemInputError(where, node, "is a value, not a table")
        last = parts[-1]
        if isinstance(node, list):
            if not last.isdigit() or int(last) >= len(node):
                raise DfemInputError(key, last, f"must be an index below {len(node)}")
            if value is None:
                raise DfemInputError(key, UNSET, "an entry of a list cannot be removed")
            node[int(last)] = value
        elif value is None:
            node.pop(last, None)
        else:
            node[last] = value
    return data


def _split_set(s: str) -> tuple[str, str]:
    if "=" not in s:
        raise DfemInputError("--set", s, "must be KEY=VALUE with a dotted key")
    k, v = s.split("=", 1)
    k = k.strip()
    if not k or any(not p for p in k.split(".")):
        raise DfemInputError("--set", s, "must be KEY=VALUE with a dotted key")
    return k, v.strip()


__all__ = [
    "ContactMaterial",
    "ElasticMaterial",
    "Scene",
    "apply_overrides",
    "load_scene",
    "scene_from_dict",
]
