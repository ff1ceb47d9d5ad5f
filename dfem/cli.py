"""The ``dfem`` command line.

Exit status: 0 done; 2 invalid input (one ``error:`` line on stderr naming the key, no
traceback, nothing in the output folder overwritten); 1 the run failed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dfem.errors import DfemInputError
from dfem.studies.runcache import from_cli

DEFAULT_SCENE = "examples/direct_shear.toml"


class _Parser(argparse.ArgumentParser):
    """argparse with the contract's one ``error:`` line (no usage block) and exit 2."""

    def error(self, message):
        print(f"error: {self.prog}: {message}", file=sys.stderr)
        sys.exit(2)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="dfem", description="Deformable-block DEM of rock")
    sub = p.add_subparsers(dest="command", required=True)
    for add in (_add_mesh, _add_run, _add_envelope, _add_biaxial_envelope, _add_compare,
                _add_calibrate, _add_paper, _add_demo, _add_meshes):
        add(sub)
    return p


def _add_mesh(sub) -> None:
    m = sub.add_parser(
        "mesh",
        help="tessellate and zone a scene; write mesh.msh, mesh.vtu,"
        " summary.json, tessellation.png",
    )
    m.add_argument("scene", help="scene file (TOML)")
    m.add_argument("-o", "--out", required=True, help="output folder")
    m.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key (dotted), e.g. tessellation.seed=3; KEY=null removes it"
        " (its default applies)",
    )


def _add_run(sub) -> None:
    r = sub.add_parser(
        "run",
        help="run the scene's laboratory test; write result.json,"
        " history.csv, run.pvd + vtu/, figures",
    )
    r.add_argument("scene", help="scene file (TOML)")
    r.add_argument("-o", "--out", required=True, help="output folder")
    r.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a scene key (dotted), e.g. test.normal_stress=2e6; KEY=null removes"
        " it (its default applies)",
    )
    r.add_argument("--quiet", action="store_true", help="no progress bar, no summary")
    r.add_argument(
        "--checkpoint-every",
        type=int,
        default=0,
        metavar="N",
        help="write a checkpoint (DIR/checkpoints/, last two kept) every N steps",
    )
    r.add_argument(
        "--resume",
        action="store_true",
        help="continue the run from the latest checkpoint in the output folder",
    )


def _add_envelope(sub) -> None:
    e = sub.add_parser("envelope", help="a direct shear test at a list of normal stresses")
    e.add_argument("scene")
    e.add_argument("-o", "--out", required=True)
    e.add_argument(
        "--normal-stress",
        default="0.3e6,0.6e6,0.9e6,1.2e6,1.5e6,1.8e6,2.1e6,2.4e6",
        help="comma-separated normal stresses [Pa] (default 0.3 to 2.4 MPa)",
    )
    e.add_argument("--seeds", type=int, default=1, help="Voronoi seeds per normal stress")
    e.add_argument("--reuse", action="store_true",
                   help="read back runs already finished in OUT (same scene and dfem"
                   " version) instead of running them again")
    e.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    e.add_argument("--no-cache", action="store_true",
                    help="neither read nor fill the run cache ($DFEM_RUN_CACHE, default"
                    " ~/.cache/dfem/runs)")
    e.add_argument(
        "--dask",
        default=None,
        metavar="ADDRESS",
        help="run on a dask distributed scheduler, e.g. tcp://127.0.0.1:8786",
    )
    e.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")


def _add_biaxial_envelope(sub) -> None:
    be = sub.add_parser(
        "biaxial-envelope",
        help="the rock's own envelope: UCS and biaxial tests at several confinements,"
        " a Mohr-Coulomb fit",
    )
    be.add_argument("scene", help='a "biaxial" (or "ucs") scene file (TOML)')
    be.add_argument("-o", "--out", required=True)
    be.add_argument(
        "--confining-stress",
        default="0,0.5e6,1e6,2e6",
        help="comma-separated confining stresses [Pa]; 0 is the UCS (default 0 to 2 MPa)",
    )
    be.add_argument("--seeds", type=int, default=1, help="Voronoi seeds per confinement")
    be.add_argument("--brazilian", default=None, metavar="SCENE",
                    help="also run this Brazilian scene (with SCENE's materials) at the same"
                    " seeds and report its tensile strength")
    be.add_argument("--reuse", action="store_true",
                    help="read back runs already finished in OUT (same scene and dfem"
                    " version) instead of running them again")
    be.add_argument("--workers", type=int, default=None, help="local processes (default: cores)")
    be.add_argument("--no-cache", action="store_true",
                    help="neither read nor fill the run cache ($DFEM_RUN_CACHE, default"
                    " ~/.cache/dfem/runs)")
    be.add_argument("--dask", default=None, metavar="ADDRESS",
                    help="run on a dask distributed scheduler")
    be.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")


def _add_compare(sub) -> None:
    cm = sub.add_parser("compare", help="two envelopes compared seed by seed (paired)")
    cm.add_argument("a", metavar="A", help="a dfem envelope output folder or its envelope.csv")
    cm.add_argument("b", metavar="B", help="the same for the other scene")
    cm.add_argument("--json", default=None, metavar="PATH",
                    help="also write the comparison as JSON to PATH")


def _add_calibrate(sub) -> None:
    c = sub.add_parser("calibrate", help="back-calculate a parameter to a target UCS")
    c.add_argument("scene")
    c.add_argument("-o", "--out", required=True)
    c.add_argument("--target-ucs", type=float, required=True, help="[Pa]")
    c.add_argument("--param", default="materials.flaw.cohesion")
    c.add_argument("--workers", type=int, default=None)
    c.add_argument("--no-cache", action="store_true",
                    help="neither read nor fill the run cache ($DFEM_RUN_CACHE, default"
                    " ~/.cache/dfem/runs)")
    c.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")


def _add_paper(sub) -> None:
    pp = sub.add_parser("paper", help="reproduce every study of the seed paper")
    pp.add_argument("-o", "--out", required=True)
    pp.add_argument("--quick", action="store_true", help="coarse, short runs (a smoke test)")
    pp.add_argument("--workers", type=int, default=None,
                    help="runs at once, each in its own process with one numba thread"
                    " (default: the number of cores)")
    pp.add_argument("--no-cache", action="store_true",
                    help="neither read nor fill the run cache ($DFEM_RUN_CACHE, default"
                    " ~/.cache/dfem/runs)")
    pp.add_argument(
        "--normal-loading",
        choices=("platen", "tilting_platen", "traction"),
        default="platen",
        help="how the direct shear studies apply the normal stress: the template's servo"
        " platen (default), the same platen free to rotate, or a traction on the"
        " specimen's top (a stress boundary)",
    )
    pp.add_argument("--seeds", type=int, default=1,
                    help="Voronoi seeds per direct shear point (mean and spread reported)")
    pp.add_argument("--reuse", action="store_true",
                    help="read back direct shear runs already finished in OUT (same scene"
                    " and dfem version) instead of running them again")
    pp.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a set-up for every scene of the studies, after their own settings"
                    " (test.* keys: the direct shear scenes only)")
    pp.add_argument("--against", default=None, metavar="DIR",
                    help="a finished `dfem paper` run drawn beside this one on every figure")
    pp.add_argument("--names", default=None, metavar="THIS,OTHER",
                    help="legend names of this run and the --against run")
    pp.add_argument("--report-only", action="store_true",
                    help="run nothing: redraw OUT's report and figures from its results.json"
                    " (e.g. beside an --against run that finished after it)")
    pp.add_argument(
        "--only",
        default=None,
        help="comma-separated studies to run again: ucs, open_joints, closed_joints,"
        " persistence, tensile_strength, block_size; the others come from the run cache"
        " (run if missing) and the report is complete (with --no-cache: only these"
        " studies, and the report has only them)",
    )


def _add_demo(sub) -> None:
    d = sub.add_parser("demo", help="the default direct shear test: the recommended set-up"
                       " (examples/direct_shear_recommended.toml: k = 0.5, closed joints, 1 MPa)")
    d.add_argument("-o", "--out", default="out/demo")
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    sub.add_parser("compile", help="compile the numba kernels once (about a minute), ahead"
                   " of the first run")


def _add_meshes(sub) -> None:
    g = sub.add_parser("meshes", help="regenerate meshes/ from the scene files in examples/")
    g.add_argument("--check", action="store_true", help="compare instead of writing")

def _mesh(scene_path: str, out: str, sets: list[str]) -> int:
    from dfem.io.meshfiles import write_mesh_outputs
    from dfem.meshing.scene_mesh import mesh_scene
    from dfem.scene import load_scene

    scene = load_scene(scene_path, sets)
    if scene.test.kind == "slope":  # the slope's profile is the specimen
        from dfem.labtests.slope import model_scene

        scene = model_scene(scene)
    meshed = mesh_scene(scene)  # every check happens before anything is written
    s = write_mesh_outputs(meshed, out)
    print(
        f"{s['blocks']} blocks, {s['zones']} zones, {s['nodes']} nodes; mean edge length"
        f" {s['mean_edge_length'] * 1e3:.2f} mm; interfaces {s['interfaces']};"
        f" joint length {s['joint_length'] * 1e3:.2f} mm -> {out}"
    )
    return 0


def _run(scene_path: str, out: str, sets: list[str], quiet: bool = False,
         checkpoint_every: int = 0, resume: bool = False) -> int:
    from dfem.labtests.run import (
        build_test,
        check_checkpoint_every,
        load_resume,
        run_test,
        summary_text,
    )
    from dfem.scene import load_scene

    scene = load_scene(scene_path, sets)
    check_checkpoint_every(checkpoint_every)
    ckpt = load_resume(out) if resume else False
    import warnings

    from dfem.mechanics.guards import DfemWarning

    seen: set[str] = set()

    def report(caught) -> None:
        for w in caught:
            if issubclass(w.category, DfemWarning) and str(w.message) not in seen:
                seen.add(str(w.message))
                print(f"warning: {w.message}", file=sys.stderr)
            elif not issubclass(w.category, DfemWarning):
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DfemWarning)
        lab = build_test(scene)  # every input check happens before anything is written
    report(caught)
    # what goes wrong while the test runs but lets it go on (a consolidation that did not
    # settle) is printed once the progress bar has gone, and is in result.json's warnings
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", DfemWarning)
        try:
            res = run_test(lab, out, progress=None if not quiet else False,
                           checkpoint_every=checkpoint_every, resume=ckpt)
        except Exception as exc:
            from dfem.errors import InstabilityError

            if isinstance(exc, InstabilityError):
                report(caught)
                print(f"run failed: {exc}\noutputs so far are in {out}", file=sys.stderr)
                return 1
            raise
    report(caught)
    if not quiet:
        print(summary_text(res))
        print(f"  -> {out}")
    return 0


def _envelope(args) -> int:
    from dfem.scene import load_scene
    from dfem.studies.envelope import envelope, parse_stresses

    scene = load_scene(args.scene, args.set)
    sn = parse_stresses(args.normal_stress)
    res = envelope(scene, sn, args.out, seeds=args.seeds, workers=args.workers, dask=args.dask,
                   reuse=args.reuse, cache=from_cli(args.no_cache))
    print("normal stress [MPa]  peak shear stress [MPa] (mean +- std over seeds)  runs with a peak")
    m = res["mean"]
    for s, p, d, n, k in zip(m["normal_stress"], m["peak_mean"], m["peak_std"], m["runs"],
                             m["peaked"], strict=True):
        flag = "" if k == n else "  * no peak in some: their maximum is not a strength"
        print(f"  {s * 1e-6:8.3f}  {p * 1e-6:8.4f} +- {d * 1e-6:.4f}  {k} of {n}{flag}")
    reused = sum(bool(r.get("reused")) for r in res["rows"])
    if reused:
        print(f"  {reused} of {len(res['rows'])} runs read back from {args.out} (--reuse)")
    cached = sum(bool(r.get("cached")) for r in res["rows"])
    print(f"  {cached} of {len(res['rows'])} runs read from the run cache")
    print(f"  -> {args.out}/envelope.csv, envelope.png")
    return 0


def _biaxial_envelope(args) -> int:
    from dfem.scene import load_scene
    from dfem.studies.biaxial_envelope import biaxial_envelope, parse_confining

    scene = load_scene(args.scene, args.set)
    s3 = parse_confining(args.confining_stress)
    br = None
    if args.brazilian:
        try:
            br = load_scene(args.brazilian)
        except DfemInputError as exc:  # the file's own error, named by the option
            raise DfemInputError("--brazilian", args.brazilian, str(exc)) from None
        if br.test.kind != "brazilian":
            raise DfemInputError("--brazilian", args.brazilian,
                                 f'a scene with test.kind = "brazilian" (it has'
                                 f' {br.test.kind!r})')
    res = biaxial_envelope(scene, s3, args.out, seeds=args.seeds, brazilian=br,
                           workers=args.workers, dask=args.dask, reuse=args.reuse,
                           cache=from_cli(args.no_cache))
    print("confining stress [MPa]  peak axial stress [MPa] (mean +- std over seeds)")
    m = res["mean"]
    for s, p, d, n in zip(m["confining_stress"], m["peak_axial_stress_mean"],
                          m["peak_axial_stress_std"], m["peak_not_reached"], strict=True):
        flag = f"  ({n} run(s) still hardening at the stop)" if n else ""
        print(f"  {s * 1e-6:8.3f}  {p * 1e-6:8.4f} +- {d * 1e-6:.4f}{flag}")
    f = res["fit"]
    print(f"  fit sigma_1 = {f['ucs'] * 1e-6:.4g} MPa + {f['q']:.4g} sigma_3"
          f" (R^2 {f['r_squared']:.4f}, {f['points']} runs)")
    if f["valid"]:
        print(f"  Mohr-Coulomb: c = {f['cohesion'] * 1e-6:.4g} MPa,"
              f" phi = {f['friction_angle']:.2f} deg")
    else:
        print("  no Mohr-Coulomb angle: the peak does not grow with the confinement (q <= 1)")
    if res["brazilian"]:
        b = res["brazilian"]
        print(f"  Brazilian tensile strength {b['tensile_strength_mean'] * 1e-6:.4g} +-"
              f" {b['tensile_strength_std'] * 1e-6:.3g} MPa (the fit's tension intercept"
              f" {-f['tension_intercept'] * 1e-6:.4g} MPa)")
    cached = sum(bool(r.get("cached")) for r in res["rows"])
    print(f"  {cached} of {len(res['rows'])} runs read from the run cache")
    print(f"  -> {args.out}/biaxial_envelope.csv, biaxial_envelope.json, biaxial_envelope.png")
    return 0


def _compare(args) -> int:
    from dfem.io.results import write_json
    from dfem.studies.compare import compare, table

    result = compare(args.a, args.b)
    if args.json:
        if Path(args.json).is_dir():
            raise DfemInputError("--json", args.json, "a file path (this is a folder)")
        try:
            write_json(args.json, result)
        except OSError as exc:
            raise DfemInputError("--json", args.json,
                                 f"a file path that can be written ({exc.strerror})") from None
    print(table(result))
    return 0


def _calibrate(args) -> int:
    from dfem.scene import load_scene
    from dfem.studies.calibrate import calibrate

    scene = load_scene(args.scene, args.set)
    r = calibrate(scene, args.target_ucs, args.out, param=args.param, workers=args.workers,
                  cache=from_cli(args.no_cache))
    print(
        f"{r['param']} = {r['value']:.6g} gives UCS {r['ucs'] * 1e-6:.4f} MPa (target"
        f" {r['target_ucs'] * 1e-6:.4f}, error {100 * r['relative_error']:.2f} %,"
        f" {len(r['evaluations'])} UCS runs, {r['runs_cached']} read from the run cache)"
        f" -> {args.out}"
    )
    if "error" in r:
        print(f"not calibrated: {r['error']}", file=sys.stderr)
    return 0 if r["converged"] else 1


def _paper(args) -> int:
    from dfem.studies.paper import rereport, run_paper

    names = tuple(args.names.split(",")) if args.names else ("this run", "against")
    if args.report_only:
        rereport(args.out, against=args.against, names=names)
        print(f"report redrawn from {args.out}/results.json -> {args.out}/report.md")
        return 0
    only = args.only.split(",") if args.only else None
    r = run_paper(args.out, quick=args.quick, workers=args.workers, only=only,
                  normal_loading=args.normal_loading, seeds=args.seeds, reuse=args.reuse,
                  sets=args.set, against=args.against,
                  names=names, cache=from_cli(args.no_cache))
    print(f"{len(r['studies'])} studies in {r['wall_time_s']:.0f} s -> {args.out}/report.md")
    if r["run_cache"] is not None:
        from dfem.studies.runcache import report_text

        print(report_text(r))
    return 0


def _demo(out: str, sets: list[str]) -> int:
    """The default direct shear test: its mesh files, then the run with results and pictures."""
    from dfem.io.examples_data import default_scene_path

    scene = str(default_scene_path())
    rc = _mesh(scene, out, sets)
    return rc or _run(scene, out, sets)


def _meshes(check: bool) -> int:
    from dfem.io.standard_meshes import regenerate

    changed = regenerate(check=check)
    if check and changed:
        print("differ from their scene files: " + ", ".join(changed), file=sys.stderr)
        return 1
    return 0


#: the subcommands that read a scene file and write into an output folder
_SCENE_TO_FOLDER = ("mesh", "run", "envelope", "biaxial-envelope", "calibrate")


def check_paths(args) -> None:
    """Every input file and output path of the command, before any work (DfemInputError
    naming the option): a scene that is no readable file, an output folder that is an
    existing file or cannot be made, a ``--json`` path that is a folder."""
    from dfem.io import paths

    if args.command in _SCENE_TO_FOLDER:
        paths.check_input_file(args.scene, "scene")
    if getattr(args, "brazilian", None):
        paths.check_input_file(args.brazilian, "--brazilian")
    if args.command == "compare":
        paths.check_input_path(args.a, "A")
        paths.check_input_path(args.b, "B")
        if args.json:
            paths.check_output_file(args.json, "--json")
    if getattr(args, "out", None) is not None:
        paths.check_output_folder(args.out, "--out")
    if args.command == "meshes" and not args.check:
        from dfem.io.standard_meshes import repo_root

        paths.check_output_folder(repo_root() / "meshes", "meshes")


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        check_paths(args)
        if args.command == "mesh":
            return _mesh(args.scene, args.out, args.set)
        if args.command == "run":
            return _run(args.scene, args.out, args.set, args.quiet, args.checkpoint_every,
                        args.resume)
        if args.command == "envelope":
            return _envelope(args)
        if args.command == "biaxial-envelope":
            return _biaxial_envelope(args)
        if args.command == "compare":
            return _compare(args)
        if args.command == "calibrate":
            return _calibrate(args)
        if args.command == "paper":
            return _paper(args)
        if args.command == "demo":
            return _demo(args.out, args.set)
        if args.command == "compile":
            from dfem.labtests.warmup import compile_kernels

            compile_kernels()
            return 0
        if args.command == "meshes":
            return _meshes(args.check)
    except DfemInputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
