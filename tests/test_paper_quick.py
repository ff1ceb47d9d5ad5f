"""`dfem paper --quick`: the reproduction pipeline runs end to end and writes its report."""

import json

import pytest

from dfem.errors import DfemInputError
from dfem.studies.paper import run_paper


def test_paper_quick_subset(tmp_path):
    # quick mode: coarse blocks, two normal stresses, 0.3 mm of shear (the numbers are not
    # the study's results; this checks the pipeline: runs, checks, figures, report)
    r = run_paper(
        tmp_path, quick=True, workers=2, progress=False, only=["persistence", "tensile_strength"]
    )
    assert set(r["studies"]) == {"persistence", "tensile_strength"}
    report = (tmp_path / "report.md").read_text()
    assert "## Persistence" in report and "## Tensile strength" in report
    assert "> Paper:" in report
    assert (tmp_path / "persistence.png").stat().st_size > 0
    data = json.loads((tmp_path / "results.json").read_text())
    assert "strength_falls_with_k" in data["checks"]["persistence"]
    # every run of the persistence series wrote its envelope table
    for case in ("k0", "k0.5", "k1"):
        assert (tmp_path / "persistence" / case / "envelope.csv").exists()
    # the tensile-strength series' 1.0 MPa case is the persistence series' k = 0 scene:
    # run once, shared, and said so in the report
    t1 = [s for s in data["studies"]["tensile_strength"] if s["label"] == "T1MPa"][0]
    k0 = [s for s in data["studies"]["persistence"] if s["label"] == "k0"][0]
    assert t1["table"]["peak_mean"] == k0["table"]["peak_mean"]
    assert "run once" in report
    # every run settled before shearing, and the report would list one that did not
    from dfem.studies.paper import report as render

    rows = [r for s in data["studies"]["persistence"] for r in s["rows"]]
    assert all(r["consolidation_settled"] for r in rows)
    assert "did not settle" not in report
    data["studies"]["persistence"][0]["rows"][0]["consolidation_settled"] = False
    assert "k0: **the consolidation did not settle**" in render(data)
    # the persistence check in words: an inversion is named with both values, and a
    # single-tessellation run says what one tessellation can tell
    p = {s["label"]: s for s in data["studies"]["persistence"]}
    ordered = data["checks"]["persistence"]["strength_falls_with_k"]
    assert ("The strength falls as k rises at every normal stress." in report) == ordered
    p["k0.5"]["table"]["peak_mean"][0] = 1.5 * p["k0"]["table"]["peak_mean"][0]
    text = render(data)
    k0, k05 = p["k0"]["table"]["peak_mean"][0], p["k0.5"]["table"]["peak_mean"][0]
    assert (f"at 0.60 MPa k0.5 carries {k05 * 1e-6:.3f} MPa, more than k0"
            f" ({k0 * 1e-6:.3f} MPa)") in text
    assert "This run used one tessellation" in text


def test_paper_quick_traction(tmp_path):
    """--normal-loading traction reaches every direct shear run of the studies and is
    stated in results.json and the report."""
    r = run_paper(tmp_path, quick=True, workers=2, progress=False, only=["closed_joints"],
                  normal_loading="traction")
    assert r["settings"]["normal_loading"] == "traction"
    assert "--normal-loading traction" in (tmp_path / "report.md").read_text()
    runs = list((tmp_path / "closed_joints").rglob("result.json"))
    assert runs
    for f in runs:
        assert json.loads(f.read_text())["normal_loading"] == "traction"


def test_paper_quick_seeds(tmp_path):
    """--seeds 2: every direct shear point runs on two tessellations; the tables are the
    means over them, and the persistence check is also made on each seed alone."""
    r = run_paper(tmp_path, quick=True, workers=2, progress=False, only=["persistence"],
                  seeds=2)
    assert r["settings"]["seeds"] == 2
    for s in r["studies"]["persistence"]:
        t = s["table"]
        assert t["runs"] == [2, 2]
        for i, sn in enumerate(t["normal_stress"]):
            peaks = [row["peak_shear_stress"] for row in s["rows"] if row["normal_stress"] == sn]
            assert sorted(row["seed"] for row in s["rows"] if row["normal_stress"] == sn) == [1, 2]
            # the table is the mean of exactly these two runs (float arithmetic only)
            assert abs(t["peak_mean"][i] - sum(peaks) / 2) <= 1e-9 * abs(t["peak_mean"][i])
    each = r["checks"]["persistence"]["strength_falls_with_k_each_seed"]
    assert set(each) == {"1", "2"} and all(len(v) == 2 for v in each.values())
    report = (tmp_path / "report.md").read_text()
    assert "--seeds 2" in report and "mean ± standard deviation over 2 seeds" in report
    # a tessellation that is not ordered on its own is named in the report
    for seed, flags in each.items():
        stresses = [f"{sn * 1e-6:.2f}" for sn, ok in
                    zip(r["studies"]["persistence"][0]["table"]["normal_stress"], flags,
                        strict=True) if not ok]
        assert (f"seed {seed} at {', '.join(stresses)} MPa" in report) == bool(stresses)
    assert "This run used one tessellation" not in report


def test_paper_seeds_input_error(tmp_path):
    """A bad seed count is an input error naming the option, before anything is written."""

    out = tmp_path / "out"
    with pytest.raises(DfemInputError, match="--seeds"):
        run_paper(out, quick=True, seeds=0)
    assert not out.exists()


def test_paper_reuse_counts_the_runs_read_back(tmp_path):
    """--reuse into the folder of an earlier run reads every direct shear run back and
    the report says so (its time is then not the reproduction's cost)."""
    first = run_paper(tmp_path, quick=True, workers=2, progress=False, only=["closed_joints"])
    assert first["runs_reused"] == 0 and first["runs"] == 2
    again = run_paper(tmp_path, quick=True, workers=2, progress=False, only=["closed_joints"],
                      reuse=True)
    assert again["runs_reused"] == again["runs"] == 2
    assert again["studies"]["closed_joints"][0]["table"] == \
        first["studies"]["closed_joints"][0]["table"]
    assert "2 of the 2 direct shear runs were read back" in (tmp_path / "report.md").read_text()


def test_paper_quick_sets_a_set_up(tmp_path, monkeypatch):
    """--set reaches every direct shear run (test.* keys only those) and the UCS
    calibration (other keys), and the report names it; the report counts the runs with a
    peak."""
    import dfem.studies.paper as paper

    seen = []
    real = paper.calibrate

    def spy(scene, *a, **kw):
        seen.append(scene)
        return real(scene, *a, **kw)

    monkeypatch.setattr(paper, "calibrate", spy)
    sets = ['test.shear_box="rising"', "materials.rock.poisson_ratio=0.25"]
    r = run_paper(tmp_path, quick=True, workers=2, progress=False,
                  only=["closed_joints", "ucs"], sets=sets)
    assert r["settings"]["sets"] == sets
    report = (tmp_path / "report.md").read_text()
    assert '--set test.shear_box="rising"' in report
    runs = list((tmp_path / "closed_joints").rglob("result.json"))
    assert runs
    for f in runs:
        assert json.loads(f.read_text())["shear_box"] == "rising"
    pc = r["checks"]["peaks"]
    assert pc["entries"] == len(runs)
    assert f"**{pc['peaked']} of the {pc['entries']} direct shear runs reach a peak**" in report
    # the UCS calibration got the rock's set, not the direct shear's test key
    (ucs,) = seen
    assert ucs.rock.poisson_ratio == 0.25 and ucs.test.kind == "ucs"


def test_paper_report_only_redraws_without_running(tmp_path, capsys):
    """--report-only redraws a finished run's report beside an --against run and runs
    nothing: the run folders stay as they were and the report keeps the commit its runs
    were made at; the settings recorded are those after --set."""
    from dfem.cli import main
    from dfem.studies.paper import rereport

    out = tmp_path / "run"
    r = run_paper(out, quick=True, workers=2, progress=False, only=["closed_joints"],
                  sets=["solver.mass_scaling=false"])
    assert r["settings"]["mass_scaling"] is False  # what ran, not the example's true
    stamped = json.loads((out / "results.json").read_text())
    stamped["commit"] = "abc1234"  # planted: a redraw must keep it, not stamp its own
    (out / "results.json").write_text(json.dumps(stamped))
    runs = {p: p.stat().st_mtime_ns for p in out.rglob("result.json")}
    assert runs
    again = rereport(out, against=out, names=("this", "that"))
    assert again["against"]["names"] == ["this", "that"]
    assert "Made with dfem" in (out / "report.md").read_text()
    assert "at commit abc1234." in (out / "report.md").read_text()
    assert {p: p.stat().st_mtime_ns for p in out.rglob("result.json")} == runs
    # a run made by another dfem version is not relabelled with this one
    stamped["dfem_version"] = "0.0.1"
    (out / "results.json").write_text(json.dumps(stamped))
    with pytest.raises(DfemInputError) as e:
        rereport(out)
    assert "--out" in str(e.value) and "0.0.1" in str(e.value)
    # a folder without a run: a clear error from the command line, no traceback
    assert main(["paper", "-o", str(tmp_path / "none"), "--report-only"]) == 2
    assert "results.json" in capsys.readouterr().err
