"""The servo's lag on the direct shear example, proportional against PI (docs/theory.md,
"Servo: integral action and a moving target").

Runs examples/direct_shear.toml at 0.3 MPa, k = 0.5, seed 1 with the proportional servo
(``integral_steps = 0``) and the PI servo at integral times of 16 (the default, 8 over the
platen's gain factor 0.5), 40, 100 and 300 steps; reports the peak, the platen stress at
the peak, and for the proportional servo how well the lag predicted from the history
(dilation rate / gain) matches the measured stress error. Then the constant normal
stiffness case at k_n = 1e11 Pa/m (1 MPa, k = 0.5): the largest |platen stress - target|
after the first 20 history rows, P against PI. Two runs side by side (both cores), about
2 minutes; JSON in benchmarks/results/servo_lag.json.

    python benchmarks/studies/servo_lag.py
"""

from __future__ import annotations

import json
import sys
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
OUT = ROOT / "benchmarks" / "results" / "servo_lag.json"
BASE = ["output.vtu_every=0", "joints.0.persistence=0.5"]
CASES = [("lag", n, ["test.normal_stress=0.3e6"]) for n in (0, 16, 40, 100, 300)] + \
        [("cns", n, ["test.normal_stress=1e6", "test.normal_stiffness=1e11"]) for n in (0, 16)]


def run(case):
    kind, steps, sets = case
    sys.path.insert(0, str(ROOT))
    import tempfile

    import numpy as np

    import dfem.mechanics.builder as builder
    from dfem.io.history import read_history_csv
    from dfem.labtests.direct_shear import NORMAL_SERVO_GAIN
    from dfem.labtests.run import build_test, run_test
    from dfem.scene import load_scene

    # integral_steps defaults to SERVO_INTEGRAL_FACTOR / gain_factor (the platen's): set it
    # per run
    builder.SERVO_INTEGRAL_FACTOR = steps * NORMAL_SERVO_GAIN
    lab = build_test(load_scene(ROOT / "examples" / "direct_shear.toml", BASE + sets))
    with tempfile.TemporaryDirectory() as tmp:
        res = run_test(lab, tmp, pictures=False, progress=False)
        h = read_history_csv(Path(tmp) / "history.csv")
    out = {"kind": kind, "integral_steps": steps, "peak_MPa": res["peak_shear_stress"] / 1e6,
           "normal_stress_at_peak_kPa": res["normal_stress_measured_at_peak"] / 1e3}
    sn = np.asarray(h["normal_stress"])
    if kind == "cns":
        out["max_tracking_error_kPa"] = float(np.abs(sn - h["normal_stress_target"])[20:].max()
                                              / 1e3)
    elif steps == 0:
        # the proportional servo's standing error is v_dilation / gain (force per width)
        g = float(lab.solver.info["servo_gain"].max())
        width = lab.scene.specimen.width
        rate = np.gradient(np.asarray(h["normal_displacement"]), np.asarray(h["time"]))
        pred = rate / g / width
        meas = sn - lab.scene.test.normal_stress
        big = np.abs(meas) > 2e3  # rows with a lag of more than 2 kPa
        rel = np.abs(pred[big] / meas[big] - 1)
        out["lag_prediction_error_median"] = float(np.median(rel))
        out["lag_prediction_error_p90"] = float(np.quantile(rel, 0.9))
        out["lag_prediction_error_max"] = float(rel.max())
        out["lag_rows_compared"] = int(big.sum())
    return out


def main() -> int:
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        rows = list(pool.map(run, CASES))
    OUT.write_text(json.dumps(rows, indent=1) + "\n")
    for r in rows:
        print(r)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
