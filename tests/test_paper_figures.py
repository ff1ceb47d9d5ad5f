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


def test_the_report_reads_each_check_against_its_bound():
    """dfem's checks in report.md: each with its bound and a verdict that can be either,
    the ``--against`` run's beside (a check it did not run reads "not run")."""
    from dfem.studies.paper_report import _checks_table

    sn = [0.3e6, 1.5e6]
    t30 = math.tan(math.radians(30.0))
    mine = {"persistence": {"k1_peak_over_normal": [1.015 * t30, 0.99 * t30],
                            "strength_falls_with_k_per_stress": [True, False]},
            "block_size": {"relative_spread": [0.04, 0.03]}}
    theirs = {"persistence": {"k1_peak_over_normal": [1.03 * t30, 1.0 * t30]}}
    against = {"names": ["paper set-up", "recommended"], "checks": theirs}
    rows = _checks_table("persistence", sn, mine, against)
    k1 = next(r for r in rows if r.startswith("| k = 1"))
    assert "| +1.5 % / -1.0 %: holds | +3.0 % / +0.0 %: fails |" in k1
    order = next(r for r in rows if r.startswith("| strength falls"))
    assert "at 1 of 2 stresses (not at 1.50 MPa): fails | not run |" in order
    assert "recommended |" in rows[1]
    spread = _checks_table("block_size", sn, mine, None)
    assert spread[-1].endswith("| within 5 % | 4 % / 3 %: holds |")
