"""history.csv rows are flushed as written; load_run gives result, history and frames."""

from __future__ import annotations

import json

import numpy as np
import pytest

from dfem.io.history import CONTRACT_COLUMNS, HistoryWriter, read_history_csv, write_history_csv
from dfem.io.load import load_run

COLS = ("step", "time", "shear_stress", "cracks_tension")


def test_every_row_is_on_disk_before_close(tmp_path):
    path = tmp_path / "history.csv"
    w = HistoryWriter(path, COLS)
    rows = [{"step": k * 100, "time": k * 1.1e-5, "shear_stress": 0.1 * k + 1 / 3,
             "cracks_tension": k} for k in range(5)]
    for k, r in enumerate(rows):
        w.write(r)
        # read through another handle while the writer is still open (a run that dies now)
        got = read_history_csv(path)
        assert len(got["step"]) == k + 1
    # repr() floats: exact round trip
    np.testing.assert_array_equal(got["shear_stress"], [r["shear_stress"] for r in rows])
    np.testing.assert_array_equal(got["time"], [r["time"] for r in rows])
    assert got["step"].dtype == np.int64
    w.close()
    w.close()  # idempotent


def test_bad_rows_are_refused(tmp_path):
    with HistoryWriter(tmp_path / "h.csv", COLS) as w:
        with pytest.raises(KeyError, match="shear_stres"):
            w.write({"shear_stres": 1.0})
        with pytest.raises(ValueError, match="3 values"):
            w.write([1, 2, 3])
        w.write({"step": 1})  # missing columns: empty cells, read back as NaN
    got = read_history_csv(tmp_path / "h.csv")
    assert np.isnan(got["time"][0]) and got["step"][0] == 1
    with pytest.raises(ValueError):
        HistoryWriter(tmp_path / "x.csv", ("a", "a"))


def test_append_continues_and_checks_the_header(tmp_path):
    path = tmp_path / "h.csv"
    with HistoryWriter(path, COLS) as w:
        w.write([0, 0.0, 0.0, 0])
    with HistoryWriter(path, COLS, append=True) as w:
        w.write([100, 1e-5, 2e5, 3])
    assert list(read_history_csv(path)["step"]) == [0, 100]
    with pytest.raises(ValueError, match="header"):
        HistoryWriter(path, ("step", "time"), append=True)


def test_a_truncated_last_line_is_dropped(tmp_path):
    path = tmp_path / "h.csv"
    path.write_text("step,time\n0,0.0\n100,1e-5\n200")
    assert list(read_history_csv(path)["step"]) == [0, 100]


def test_whole_table_writer_and_contract_columns(tmp_path):
    t = {c: np.arange(3) * 1.5 for c in CONTRACT_COLUMNS}
    write_history_csv(tmp_path / "h.csv", t)
    got = read_history_csv(tmp_path / "h.csv")
    assert tuple(got) == CONTRACT_COLUMNS
    np.testing.assert_array_equal(got["shear_stress"], t["shear_stress"])


def test_load_run_reads_everything_lazily(tmp_path):
    from output_fixtures import build

    from dfem.io.vtu import FrameWriter

    model, state, contacts, solver, _ = build(steps=0)
    w = FrameWriter(tmp_path, every=100)
    from dfem.mechanics.contact.driver import run_with_contacts

    with HistoryWriter(tmp_path / "history.csv", COLS) as h:
        for _ in range(3):
            run_with_contacts(solver, state, contacts, 100, chunk=100)
            w.maybe_write(model, state, contacts)
            h.write({"step": state.step, "time": state.time, "shear_stress": 1.0,
                     "cracks_tension": contacts.crack_counts()["tension"]})
    (tmp_path / "result.json").write_text(json.dumps({"cycles": state.step}))
    run = load_run(tmp_path)
    assert run.result == {"cycles": 300}
    assert list(run.history["step"]) == [100, 200, 300]
    assert len(run.frames) == 3 and not run.frames._cache  # nothing read yet
    t, grid = run.frames[-1]
    assert t == state.time and run.times[-1] == state.time
    np.testing.assert_array_equal(np.asarray(grid.points)[:, :2], state.node_x)
    assert "von_mises" in grid.cell_data
    assert len(run.frames._cache) == 1
    t, lines = run.contact_frames[-1]
    assert "state" in lines.cell_data
    with pytest.raises(FileNotFoundError):
        load_run(tmp_path / "nope")
