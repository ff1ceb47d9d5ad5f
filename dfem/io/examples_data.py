"""Where the example scene files are."""

from __future__ import annotations

from pathlib import Path

from dfem.errors import DfemInputError


def default_scene_path() -> Path:
    """``examples/direct_shear_recommended.toml`` of the source checkout: dfem's recommended
    direct shear set-up on the seed paper's specimen (``make demo`` runs it; the paper's own
    set-up is ``examples/direct_shear.toml``)."""
    from dfem.io.standard_meshes import repo_root

    p = repo_root() / "examples" / "direct_shear_recommended.toml"
    if not p.exists():
        raise DfemInputError("scene", str(p), "the default scene ships with the source checkout")
    return p
