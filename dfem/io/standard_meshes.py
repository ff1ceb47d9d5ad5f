"""The paper's standard specimens in ``meshes/``, made from the scene files in ``examples/``.

``dfem meshes`` (or ``make meshes``) regenerates them; ``dfem meshes --check`` (and a test)
confirms the committed files are exactly what the scene files give.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

#: meshes/NAME.msh <- examples/SCENE with these --set overrides
STANDARD = {
    "ucs_2to1_7mm": ("ucs.toml", []),
    "direct_shear_k0": ("direct_shear.toml", ["joints.0.persistence=0.0"]),
    "direct_shear_k025": ("direct_shear.toml", ["joints.0.persistence=0.25"]),
    "direct_shear_k05": ("direct_shear.toml", ["joints.0.persistence=0.5"]),
    "direct_shear_k07": ("direct_shear.toml", ["joints.0.persistence=0.7"]),
    "direct_shear_k1": ("direct_shear.toml", ["joints.0.persistence=1.0"]),
}


def repo_root() -> Path:
    """The source checkout (``examples/`` and ``meshes/`` live there)."""
    return Path(__file__).resolve().parents[2]


def regenerate(*, check: bool = False, root: Path | None = None) -> list[str]:
    """Write (or, with ``check``, compare) every standard mesh; returns the names that differ."""
    from dfem.io.meshfiles import write_msh
    from dfem.io.results import atomic_write_bytes
    from dfem.meshing.scene_mesh import mesh_scene
    from dfem.scene import load_scene

    root = root or repo_root()
    (root / "meshes").mkdir(exist_ok=True)
    differ = []
    for name, (scene_file, sets) in STANDARD.items():
        meshed = mesh_scene(load_scene(root / "examples" / scene_file, sets))
        target = root / "meshes" / f"{name}.msh"
        with tempfile.TemporaryDirectory() as tmp:
            fresh = Path(tmp) / "m.msh"
            write_msh(meshed.mesh, fresh)
            new = fresh.read_bytes()
        old = target.read_bytes() if target.exists() else None
        if old != new:
            differ.append(name)
            if not check:
                atomic_write_bytes(target, new)
        print(
            f"{name}: {meshed.mesh.block_count} blocks, {meshed.mesh.zone_count} zones"
            + (" (differs)" if old != new and check else "")
        )
    return differ
