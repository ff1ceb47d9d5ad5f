"""Kratos Multiphysics side of the peer benchmark; runs in the peer's own venv.

``python kratos_worker.py CASE.npz OUT.npz`` (started by ``benchmarks/peers/run.py`` with
``OMP_NUM_THREADS`` set: Kratos reads it when it starts). CASE holds the mesh of
``bar.py`` (``x``, ``tris``, ``fix_x``, ``fix_y``, ``load_nodes``, ``load_fx``), ``dt``,
``steps``, ``warm``, ``repeat`` and ``element`` (a Kratos element name).

The structural mechanics application's explicit solver (``solver_type`` "Dynamic",
``time_integration_method`` "explicit", ``scheme_type`` "central_differences", lumped
mass, Rayleigh damping 0) on a model part built here node by node. Timed: ``steps``
solution steps (AdvanceInTime, InitializeSolutionStep, Predict, SolveSolutionStep,
FinalizeSolutionStep: what ``AnalysisStage.RunSolutionLoop`` does per step, less output)
after ``warm`` untimed steps, ``repeat`` times; the best segment counts. Not timed:
import, model part, materials, ``Initialize``.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from bar import DENSITY, POISSON, YOUNG  # noqa: E402


def build(case, tmp):
    import KratosMultiphysics as KM
    import KratosMultiphysics.StructuralMechanicsApplication as SMA
    from KratosMultiphysics.StructuralMechanicsApplication import (
        python_solvers_wrapper_structural as wrapper,
    )

    KM.Logger.GetDefaultOutput().SetSeverity(KM.Logger.Severity.WARNING)
    mat = os.path.join(tmp, "materials.json")
    with open(mat, "w") as f:
        json.dump({"properties": [{
            "model_part_name": "Structure.domain", "properties_id": 1,
            "Material": {"constitutive_law": {"name": "LinearElasticPlaneStrain2DLaw"},
                         "Variables": {"DENSITY": DENSITY, "YOUNG_MODULUS": YOUNG,
                                       "POISSON_RATIO": POISSON, "THICKNESS": 1.0},
                         "Tables": {}}}]}, f)
    dt = float(case["dt"])
    settings = KM.Parameters(json.dumps({
        "solver_type": "Dynamic", "time_integration_method": "explicit",
        "scheme_type": "central_differences", "time_step_prediction_level": 0,
        "rayleigh_alpha": 0.0, "rayleigh_beta": 0.0,
        "model_part_name": "Structure", "domain_size": 2, "echo_level": 0,
        "model_import_settings": {"input_type": "use_input_model_part"},
        "material_import_settings": {"materials_filename": mat},
        "time_stepping": {"time_step": dt}}))
    model = KM.Model()
    solver = wrapper.CreateSolverByParameters(model, settings, "OpenMP")
    solver.AddVariables()
    mp = model["Structure"]
    mp.ProcessInfo[KM.DOMAIN_SIZE] = 2
    dom = mp.CreateSubModelPart("domain")
    x = case["x"]
    for i, (px, py) in enumerate(x):
        dom.CreateNewNode(i + 1, float(px), float(py), 0.0)
    prop = mp.GetProperties()[1]
    name = str(case["element"])
    for e, (a, b, c) in enumerate(case["tris"]):
        dom.CreateNewElement(name, e + 1, [int(a) + 1, int(b) + 1, int(c) + 1], prop)
    load = mp.CreateSubModelPart("load")
    load.AddNodes([int(n) + 1 for n in case["load_nodes"]])
    for k, (n, fx) in enumerate(zip(case["load_nodes"], case["load_fx"], strict=True)):
        cond = load.CreateNewCondition("PointLoadCondition2D1N", k + 1, [int(n) + 1], prop)
        cond.SetValue(SMA.POINT_LOAD, KM.Vector([float(fx), 0.0, 0.0]))
    solver.ImportModelPart()
    solver.PrepareModelPart()
    solver.AddDofs()
    for node in mp.Nodes:
        node.Fix(KM.DISPLACEMENT_Z)
    for n in case["fix_x"]:
        mp.GetNode(int(n) + 1).Fix(KM.DISPLACEMENT_X)
    for n in case["fix_y"]:
        mp.GetNode(int(n) + 1).Fix(KM.DISPLACEMENT_Y)
    solver.Initialize()
    return KM, model, solver, mp


def advance(solver, t, steps):
    for _ in range(steps):
        t = solver.AdvanceInTime(t)
        solver.InitializeSolutionStep()
        solver.Predict()
        solver.SolveSolutionStep()
        solver.FinalizeSolutionStep()
    return t


def main(case_path, out_path):
    case = dict(np.load(case_path))
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        KM, model, solver, mp = build(case, tmp)
        setup = time.perf_counter() - t0
        warm, steps = int(case["warm"]), int(case["steps"])
        t = advance(solver, 0.0, warm)
        walls = []
        for _ in range(int(case.get("repeat", 1))):
            t1 = time.perf_counter()
            t = advance(solver, t, steps)
            walls.append(time.perf_counter() - t1)
        n = mp.NumberOfNodes()
        u = np.zeros((n, 2))
        v = np.zeros((n, 2))
        for node in mp.Nodes:
            i = node.Id - 1
            u[i] = (node.GetSolutionStepValue(KM.DISPLACEMENT_X),
                    node.GetSolutionStepValue(KM.DISPLACEMENT_Y))
            v[i] = (node.GetSolutionStepValue(KM.VELOCITY_X),
                    node.GetSolutionStepValue(KM.VELOCITY_Y))
        threads = KM.ParallelUtilities.GetNumThreads()
        version = getattr(KM, "__version__", "")
    np.savez(out_path, u=u, v=v, wall=min(walls), walls=walls, setup=setup, time=t, threads=threads,
             elements=mp.NumberOfElements(), version=version)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
