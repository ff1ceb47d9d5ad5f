"""`test.box_gap`: the direct shear box's gap between its halves, 10 % of the height unless
given; the walls start and end half of it from the shear plane; a gap that leaves no wall,
or the key on another test, is an input error naming it."""

from pathlib import Path

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.labtests.run import build_test
from dfem.scene import load_scene

EX = Path(__file__).resolve().parents[1] / "examples"
COARSE = ["tessellation.edge_length=0.012", "mesh.zone_size=0.006", "output.vtu_every=0"]


def _wall_ends(lab):
    """The y of the left walls' corners at x = 0 (the lower wall's top, the upper's foot)."""
    m = lab.model
    x = np.asarray(m.node_x0)[m.deformable_node_count:]  # the rigid bodies' corners
    return sorted({round(float(y), 9) for xx, y in x if abs(xx) < 1e-12 and 0.0 < y < 0.05})


@pytest.mark.parametrize("gap", [None, 0.011, 0.002])
def test_the_walls_stand_half_the_gap_from_the_plane(gap):
    sets = COARSE + ([] if gap is None else [f"test.box_gap={gap}"])
    lab = build_test(load_scene(EX / "direct_shear.toml", sets))
    g = 0.1 * 0.05 if gap is None else gap  # the example: H = 50 mm, plane at mid-height
    # 1e-12: the same gap to rounding (0.1 x 0.05 against the literal 0.005)
    assert lab.info["box_gap"] == pytest.approx(g, rel=1e-12)
    # 1e-9 m: _wall_ends rounds the corners to the nanometre to merge the walls' shared ones
    assert _wall_ends(lab) == pytest.approx([0.025 - g / 2, 0.025 + g / 2], abs=1e-9)


@pytest.mark.parametrize("sets, match", [
    (["test.box_gap=0.05"], "must leave both boxes a wall"),
    (["test.box_gap=0.02", "test.shear_plane_y=0.008"], "must leave both boxes a wall"),
    (["test.box_gap=-0.001"], "test.box_gap"),
])
def test_a_gap_without_walls_is_an_input_error(sets, match):
    with pytest.raises(DfemInputError, match=match) as e:
        build_test(load_scene(EX / "direct_shear.toml", COARSE + sets))
    assert "test.box_gap" in str(e.value)


def test_box_gap_belongs_to_the_direct_shear_test():
    with pytest.raises(DfemInputError, match='acts only with test.kind = "direct_shear"'):
        load_scene(EX / "ucs.toml", ["test.box_gap=0.005"])
