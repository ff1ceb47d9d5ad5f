"""What writing the VTU frames on a thread of their own saves on a whole `dfem run`.

Run: ``.venv/bin/python benchmarks/vtu_thread.py`` (about 2 minutes; not part of ``make
bench``). Options: ``--rounds 3``, ``--shear 2e-3`` (m of shear), ``--vtu-every 2000``,
``--json PATH``; ``--markdown PATH`` prints the table of a written JSON.

The direct shear example (``examples/direct_shear.toml``, one solver thread) runs through
``dfem.labtests.base.run_lab`` with the frames ``dfem run`` writes (a zones and a contacts
file every ``output.vtu_every`` steps), once with the frames compressed and written at
once on the solver's thread (``FrameWriter(background=False)``, as dfem first wrote them)
and once on a writer thread of their own (``background=True``, what ``dfem.labtests.run`` uses
since). The two alternate over ``--rounds`` rounds in one process, so that a drift of the
shared host's speed falls on both. Per run: the whole loop's wall time (consolidation,
shear, frames, the final frame included; what a user waits for before the pictures),
the loop time ``result.json`` books (``wall_time_s``: the solver chunks alone), the time
the solver's thread spent on frames, and the time the frames took to compress and write
on whichever thread. Both runs must give the same peak to the bit (the frames do not
touch the state). Writes ``benchmarks/results/vtu_thread.json``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from _report import cli, header, save  # noqa: E402

SCENE = ROOT / "examples" / "direct_shear.toml"
OUT = ROOT / "benchmarks" / "results" / "vtu_thread.json"
MODES = {"at once": False, "writer thread": True}


def one(background: bool, shear: float, every: int) -> dict:
    from dfem.io.vtu import FrameWriter
    from dfem.labtests.base import run_lab
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    scene = load_scene(SCENE, [f"test.max_shear_displacement={shear}", "solver.threads=1",
                               f"output.vtu_every={every}"])
    lab = build_test(scene)
    with tempfile.TemporaryDirectory() as tmp:
        frames = FrameWriter(tmp, every=every, background=background)
        t0 = time.perf_counter()
        res = run_lab(lab, tmp, progress=False, frames=frames)
        total = time.perf_counter() - t0
    return {"total_s": total, "loop_s": res["wall_time_s"], "frames": frames.frames_written,
            "solver_thread_frames_s": frames.seconds, "write_s": frames.write_seconds,
            "cycles": res["cycles"], "peak_shear_stress": res["peak_shear_stress"],
            "warm_up_s": res.get("warm_up_time_s", 0.0)}


def table(rep: dict) -> str:
    lines = [f"Command: `{rep['command']}` ({rep['date']}; {rep['rounds']} rounds, "
             f"{rep['shear_mm']:g} mm of shear, a frame every {rep['vtu_every']} steps).", "",
             "| frames written | runs | whole loop [s] | loop time booked [s] | solver thread "
             "on frames [s] | compressing and writing [s] | frames |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for mode in MODES:
        rs = [r for r in rep["runs"] if r["mode"] == mode]

        def med(k, rs=rs):
            return statistics.median(r[k] for r in rs)

        lines.append(f"| {mode} | {len(rs)} | {med('total_s'):.2f} | {med('loop_s'):.2f} | "
                     f"{med('solver_thread_frames_s'):.2f} | {med('write_s'):.2f} | "
                     f"{rs[0]['frames']} |")
    lines.append("")
    lines.append("Medians over the rounds. Whole loop, round by round (at once / writer "
                 "thread): " + ", ".join(f"{a:.2f} / {b:.2f}" for a, b in rep["pairs"])
                 + f". Median ratio {rep['median_ratio']:.3f}; same peak in every run: "
                 f"{rep['same_peak']}.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--shear", type=float, default=2e-3)
    ap.add_argument("--vtu-every", type=int, default=2000)
    ap.add_argument("--json", default=str(OUT))
    a = ap.parse_args(argv)
    rep = header(__file__, argv) | {"rounds": a.rounds, "shear_mm": a.shear * 1e3,
                                    "vtu_every": a.vtu_every, "runs": []}
    one(True, 2e-5, a.vtu_every)  # compile / load the kernels outside the timed runs
    for k in range(a.rounds):
        order = list(MODES) if k % 2 == 0 else list(MODES)[::-1]
        for mode in order:
            r = one(MODES[mode], a.shear, a.vtu_every)
            rep["runs"].append({"round": k, "mode": mode, **r})
            print(f"round {k} {mode}: {r['total_s']:.2f} s", file=sys.stderr)
    by = {(r["round"], r["mode"]): r["total_s"] for r in rep["runs"]}
    rep["pairs"] = [(by[(k, "at once")], by[(k, "writer thread")]) for k in range(a.rounds)]
    rep["median_ratio"] = statistics.median(x / y for x, y in rep["pairs"])
    rep["same_peak"] = len({r["peak_shear_stress"] for r in rep["runs"]}) == 1
    save(rep, a.json, table(rep))
    return rep


if __name__ == "__main__":
    cli(main, table)
