"""Where the peer's step time goes: the five solver calls of one explicit step, timed apart.

Run in the peer's venv: ``OMP_NUM_THREADS=1 .venv-peers/bin/python
benchmarks/peers/kratos_profile.py [ELEMENTS] [ELEMENT_NAME]`` (defaults 10000,
SmallDisplacementElement2D3N). The bar of ``bar.py``; the time step 0.4 h / c_p (h the
cell height, c_p the P-wave speed: below the critical step of these triangles; this venv
has no dfem to compute dfem's step, and the cost per step does not depend on it). Prints
microseconds per step for AdvanceInTime (CloneTimeStep), InitializeSolutionStep, Predict,
SolveSolutionStep (the element loop: internal forces, assembly, nodal update) and
FinalizeSolutionStep, and their sum per element.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import bar  # noqa: E402
import kratos_worker  # noqa: E402


def main(elements=10_000, element="SmallDisplacementElement2D3N", steps=30):
    mesh = bar.bar_mesh(elements)
    lam, mu = bar.lame()
    c_p = np.sqrt((lam + 2 * mu) / bar.DENSITY)
    h = bar.HEIGHT / int(mesh["ny"])
    dt = 0.4 * h / c_p
    with tempfile.TemporaryDirectory() as tmp:
        _, _, solver, mp = kratos_worker.build({**mesh, "dt": dt, "element": element}, tmp)
        t = kratos_worker.advance(solver, 0.0, 3)
        acc = np.zeros(5)
        for _ in range(steps):
            c = [time.perf_counter()]
            t = solver.AdvanceInTime(t)
            c.append(time.perf_counter())
            solver.InitializeSolutionStep()
            c.append(time.perf_counter())
            solver.Predict()
            c.append(time.perf_counter())
            solver.SolveSolutionStep()
            c.append(time.perf_counter())
            solver.FinalizeSolutionStep()
            c.append(time.perf_counter())
            acc += np.diff(c)
        us = 1e6 * acc / steps
        names = ("advance", "initialize", "predict", "solve", "finalize")
        print(f"{element}, {mp.NumberOfElements()} elements, us per step: "
              + ", ".join(f"{n} {v:.0f}" for n, v in zip(names, us, strict=True))
              + f"; total {1e3 * us.sum() / mp.NumberOfElements():.0f} ns per element-step,"
              f" solve {100 * us[3] / us.sum():.0f} %")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(float(args[0])) if args else 10_000,
         args[1] if len(args) > 1 else "SmallDisplacementElement2D3N")
