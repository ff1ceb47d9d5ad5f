"""`dfem envelope`: local processes and a real local dask cluster give the same numbers."""

from pathlib import Path

import pytest

from dfem.scene import load_scene
from dfem.studies.envelope import analytic_branches, envelope

ROOT = Path(__file__).resolve().parents[1]

# coarse blocks and 0.05 mm of shear: each run takes seconds; the comparison is about the
# sweep machinery (same task -> same result wherever it runs), not about strength
SETS = [
    "tessellation.edge_length=0.012",
    "mesh.zone_size=0.006",
    "test.max_shear_displacement=5e-5",
    "output.vtu_every=0",
    "output.history_every=200",
]


def test_dask_cluster_equals_local_processes(tmp_path):
    distributed = pytest.importorskip("distributed")
    scene = load_scene(ROOT / "examples" / "direct_shear.toml", SETS)
    stresses = [0.5e6, 1.5e6]
    local = envelope(scene, stresses, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(
        n_workers=2,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address=None,
    ) as cluster:
        viadask = envelope(
            scene, stresses, tmp_path / "dask", dask=cluster.scheduler_address, progress=False
        )
    for a, b in zip(local["rows"], viadask["rows"], strict=True):
        assert a["normal_stress"] == b["normal_stress"]
        # single-threaded deterministic runs of the same task: bitwise the same answer
        assert a["peak_shear_stress"] == b["peak_shear_stress"]
        assert a["residual_shear_stress"] == b["residual_shear_stress"]
    assert (tmp_path / "dask" / "envelope.csv").exists()
    assert (tmp_path / "dask" / "envelope.png").stat().st_size > 0


def test_analytic_branches_of_the_scene():
    scene = load_scene(ROOT / "examples" / "direct_shear.toml")
    br = analytic_branches(scene)
    T, c = 1.1e6, 1.2e6
    tan37 = 0.7535540501027942  # tan(37 deg)
    # Eq. (6) with compression positive, the Coulomb line, the k-weighted average (k = 0.5)
    assert br["tension (Eq. 6)"](1e6) == pytest.approx((T * (T + 1e6)) ** 0.5, rel=1e-12)
    assert br["Coulomb c + σ tanφ"](1e6) == pytest.approx(c + 1e6 * tan37, rel=1e-12)
    kw = [v for k, v in br.items() if k.startswith("k-weighted")][0]
    assert kw(1e6) == pytest.approx(
        0.5 * (1e6 * 0.5773502691896258) + 0.5 * (c + 1e6 * tan37), rel=1e-12
    )


def test_reuse_reads_back_finished_runs_of_the_same_scene(tmp_path):
    """--reuse: a finished run of the same scene is read back, not run again; a run of
    another scene, or one whose result.json was cut short, runs again."""
    import json

    scene = load_scene(ROOT / "examples" / "direct_shear.toml", SETS)
    out = tmp_path / "env"
    first = envelope(scene, [0.5e6], out, seeds=2, workers=2, progress=False)
    assert not any(r["reused"] for r in first["rows"])
    again = envelope(scene, [0.5e6], out, seeds=2, workers=2, progress=False, reuse=True)
    assert all(r["reused"] for r in again["rows"])
    assert [r["peak_shear_stress"] for r in again["rows"]] == \
        [r["peak_shear_stress"] for r in first["rows"]]
    # one run's result.json cut short (an interrupted write): that run alone runs again
    cut = out / "sn_0.500MPa_seed_2" / "result.json"
    cut.write_text(cut.read_text()[:50])
    third = envelope(scene, [0.5e6], out, seeds=2, workers=2, progress=False, reuse=True)
    assert [r["reused"] for r in third["rows"]] == [True, False]
    assert third["rows"][1]["peak_shear_stress"] == first["rows"][1]["peak_shear_stress"]
    assert "scene_sha256" in json.loads(cut.read_text())
    # another scene (a different flaw cohesion) in the same folder: nothing is reused
    other = load_scene(ROOT / "examples" / "direct_shear.toml",
                       [*SETS, "materials.flaw.cohesion=2.0e6"])
    fourth = envelope(other, [0.5e6], out, seeds=2, workers=2, progress=False, reuse=True)
    assert not any(r["reused"] for r in fourth["rows"])


def test_scene_fingerprint_follows_every_key():
    from dfem.scene import scene_fingerprint

    a = load_scene(ROOT / "examples" / "direct_shear.toml", SETS)
    b = load_scene(ROOT / "examples" / "direct_shear.toml", SETS)
    c = load_scene(ROOT / "examples" / "direct_shear.toml", [*SETS, "tessellation.seed=2"])
    assert scene_fingerprint(a) == scene_fingerprint(b)
    assert scene_fingerprint(a) != scene_fingerprint(c)
