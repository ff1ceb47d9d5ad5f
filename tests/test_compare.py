"""`dfem compare A B`: two envelopes compared seed by seed."""

import csv
import json
import math

import pytest

from dfem.cli import main
from dfem.errors import DfemInputError
from dfem.studies.compare import compare, table

FIELDS = ["normal_stress", "seed", "peak_shear_stress", "peak_reached"]


def _csv(path, rows):
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=FIELDS)
        w.writeheader()
        for sn, seed, peak in rows:
            w.writerow({"normal_stress": sn, "seed": seed, "peak_shear_stress": peak,
                        "peak_reached": True})
    return path


def test_paired_differences_by_hand(tmp_path):
    # A = B + (0.1, 0.3, -0.1) MPa on seeds 1-3 at 0.3 MPa; a seed only A has (4) and a
    # normal stress only B has (0.9 MPa) are left out
    b = {1: 1.0e6, 2: 1.2e6, 3: 0.9e6}
    a = {1: 1.1e6, 2: 1.5e6, 3: 0.8e6, 4: 5.0e6}
    pa = _csv(tmp_path / "a" / "envelope.csv", [(0.3e6, s, p) for s, p in a.items()])
    pb = _csv(tmp_path / "b.csv", [(0.3e6, s, p) for s, p in b.items()] + [(0.9e6, 1, 2e6)])
    r = compare(pa.parent, pb)  # a folder or the file itself
    assert len(r["rows"]) == 1
    row = r["rows"][0]
    assert row["seeds"] == [1, 2, 3] and row["a_larger"] == 2
    d = [0.1e6, 0.3e6, -0.1e6]
    mean = sum(d) / 3
    sd = math.sqrt(sum((x - mean) ** 2 for x in d) / 2)
    # float arithmetic on values of order 1e6 only: relative 1e-12
    assert row["difference_mean"] == pytest.approx(mean, rel=1e-12)
    assert row["difference_standard_error"] == pytest.approx(sd / math.sqrt(3), rel=1e-12)
    assert row["a_mean"] == pytest.approx((1.1e6 + 1.5e6 + 0.8e6) / 3, rel=1e-12)
    text = table(r)
    assert "| 0.30 | 3 | 1.133 ± 0.351 | 1.033 ± 0.153 | +0.100 | 0.115 | +0.9 | 2 of 3 |" in text


def test_one_seed_has_no_standard_error(tmp_path):
    pa = _csv(tmp_path / "a.csv", [(1e6, 1, 2e6)])
    pb = _csv(tmp_path / "b.csv", [(1e6, 1, 1.5e6)])
    r = compare(pa, pb)
    assert r["rows"][0]["difference_standard_error"] is None
    assert "| 1.00 | 1 | 2.000 ± - | 1.500 ± - | +0.500 | - | - | 1 of 1 |" in table(r)


def test_cli_prints_and_writes_json(tmp_path, capsys):
    pa = _csv(tmp_path / "a.csv", [(1e6, s, 2e6 + s) for s in (1, 2)])
    pb = _csv(tmp_path / "b.csv", [(1e6, s, 1e6 + 3 * s) for s in (1, 2)])
    out = tmp_path / "cmp" / "compare.json"
    assert main(["compare", str(pa), str(pb), "--json", str(out)]) == 0
    assert "| 1.00 | 2 |" in capsys.readouterr().out
    assert json.loads(out.read_text())["rows"][0]["seeds"] == [1, 2]


@pytest.mark.parametrize("case", ["missing", "not_an_envelope", "no_shared_run", "bad_number"])
def test_input_errors_name_the_argument(tmp_path, capsys, case):
    good = _csv(tmp_path / "good.csv", [(1e6, 1, 2e6)])
    other = tmp_path / "other.csv"
    if case == "missing":
        other = tmp_path / "nowhere"
    elif case == "not_an_envelope":
        other.write_text("a,b\n1,2\n")
    elif case == "no_shared_run":
        _csv(other, [(2e6, 1, 2e6)])
    else:
        other.write_text("normal_stress,seed,peak_shear_stress\n1e6,one,2e6\n")
    with pytest.raises(DfemInputError) as exc:
        compare(good, other)
    assert exc.value.key == "B"
    assert main(["compare", str(good), str(other)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: B = ")


def test_json_path_errors_name_the_option(tmp_path, capsys):
    pa = _csv(tmp_path / "a.csv", [(1e6, 1, 2e6)])
    blocker = tmp_path / "file"
    blocker.write_text("x")
    # a folder, and a path under a file (its parent cannot be made)
    for bad in (tmp_path, blocker / "c.json"):
        assert main(["compare", str(pa), str(pa), "--json", str(bad)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: --json = ")
    assert blocker.read_text() == "x"
