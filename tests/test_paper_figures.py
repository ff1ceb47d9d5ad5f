"""The paper figures: Lajtai's regimes, a second set-up drawn beside the first, and the
input errors of ``--against`` / ``--names``."""

import math

import numpy as np
import pytest

from dfem.errors import DfemInputError
from dfem.scene import load_scene
from dfem.studies.paper import run_paper
from dfem.studies.paper_figures import figures, lajtai, strength

S = {"c": 1.2e6, "phi": 37.0, "T": 1.1e6, "c_j": 0.1e6, "phi_j": 30.0}


def test_lajtai_regimes_are_k_weighted_bridge_and_joint():
    sigma = np.linspace(0.0, 3e6, 7)
    tension = np.sqrt(S["T"] * (S["T"] + sigma))
    shear = S["c"] + sigma * math.tan(math.radians(S["phi"]))
    joint = S["c_j"] + sigma * math.tan(math.radians(S["phi_j"]))
    r0 = lajtai({**S, "k": 0.0}, sigma)
    assert np.allclose(r0["tension"], tension, rtol=1e-12)
    assert np.allclose(r0["shear"], shear, rtol=1e-12)
    r1 = lajtai({**S, "k": 1.0}, sigma)  # a persistent joint: both are its friction line
    assert np.allclose(r1["tension"], joint, rtol=1e-12)
    assert np.allclose(r1["shear"], joint, rtol=1e-12)
    r = lajtai({**S, "k": 0.4}, sigma)
    assert np.allclose(r["tension"], 0.4 * joint + 0.6 * tension, rtol=1e-12)
    assert r0["tension"][0] == pytest.approx(S["T"])  # Eq. 6 at sigma = 0: tau = T


def test_strength_reads_the_scene():
    sc = load_scene("examples/direct_shear.toml", ["joints.0.persistence=0.7"])
    s = strength(sc)
    assert s["k"] == 0.7
    assert s["c"] == sc.flaw.cohesion and s["T"] == sc.flaw.tensile_strength
    assert s["phi_j"] == sc.materials["joint"].friction_angle


def _results(scale):
    def entry(label, k):
        return {"label": label, "strength": {**S, "k": k},
                "table": {"normal_stress": [0.5e6, 1e6], "peak_mean": [scale * 0.6e6, scale * 1e6],
                          "peak_std": [0.0, 0.0], "runs": [1, 1], "peaked": [True, False]}}
    return {"studies": {"ucs": {}, "persistence": [entry("k0", 0.0), entry("k1", 1.0)],
                        "block_size": [entry("L5mm", 0.0)]}}


def test_figures_draw_both_setups(tmp_path):
    written = figures(_results(1.0), tmp_path, against=_results(1.2), names=("a", "b"))
    assert written == ["persistence.png", "block_size.png"]
    for name in written:
        assert (tmp_path / name).stat().st_size > 10_000


def test_against_and_names_errors(tmp_path):
    with pytest.raises(DfemInputError) as e:
        run_paper(tmp_path / "p", quick=True, against=tmp_path / "nothing")
    assert "--against" in str(e.value)
    with pytest.raises(DfemInputError) as e:
        run_paper(tmp_path / "p", quick=True, names=("only one",))
    assert "--names" in str(e.value)
    assert not (tmp_path / "p").exists()  # nothing written before the input is checked
