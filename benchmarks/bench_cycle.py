"""Where the cycle time goes on the paper's direct shear specimen, and dfem's all-in cost
against the bare kernel.

Run: ``.venv/bin/python benchmarks/bench_cycle.py [--quick]`` (part of ``make bench``).
Writes ``benchmarks/results/cycle.json`` and the table between the ``bench_cycle`` markers
of docs/performance.md.

Specimen: ``examples/direct_shear.toml`` built by the direct shear template (as ``dfem run``
builds it), consolidated, then sheared for a few thousand cycles so that the contacts slip.
On that one state, in one process, one thread:

1. **parts**: each kernel of the step alone, ``n`` steps inside one compiled loop, on copies
   of the state (benchmarks/cycle_parts.py): zone forces, node update, rigid bodies,
   contacts; the whole compiled step (``run_steps``); one broad-phase rebuild; the bare
   kernel (zone forces + node update + local damping, nothing else) on the same zones;
2. **all-in**: the loop body of ``dfem.labtests.base.run_lab`` (what ``dfem run`` does):
   ``run_with_contacts`` chunks of ``output.history_every`` steps (broad-phase rebuilds
   when the contacts ask, servo, crack books), a history row measured and written to a
   CSV file after each chunk, VTU frames every ``output.vtu_every`` steps;
3. **output**: one history row (measure + write) and one VTU frame, timed alone and spread
   over their cadence.

Parts and all-in segments are interleaved, ``ROUNDS`` times; every figure is the minimum
over the rounds (the machine is shared: the minimum is the least disturbed). The all-in /
bare ratio is the ratio of those minima. Without ``--quick`` a whole default run
(``dfem.labtests.run.run_test`` with output and without pictures) is timed once as well, with the
broad-phase time it spent (``Contacts.detect_seconds``), and 2 threads are measured.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
OUT = HERE / "results" / "cycle.json"
SCENE = ROOT / "examples" / "direct_shear.toml"
QUICK = "--quick" in sys.argv or os.environ.get("DFEM_BENCH_QUICK") == "1"
ROUNDS = 3 if QUICK else 7
PART_STEPS = 300 if QUICK else 1000
SEGMENT_STEPS = 2000 if QUICK else 6000

from cycle_parts import Parts  # noqa: E402

import dfem.mechanics.solver as solver_mod  # noqa: E402
from dfem.mechanics.contact.driver import run_with_contacts  # noqa: E402


def build_lab(threads=1):
    from dfem.labtests.run import build_test
    from dfem.scene import load_scene

    # stopped at 2 mm, the length the per-run figures of docs/performance.md are quoted at
    # (a run to the confirmed peak: benchmarks/peak_stop_cost.py)
    lab = build_test(load_scene(SCENE, [f"solver.threads={threads}",
                                        "test.max_shear_displacement=2e-3"]))
    lab.prepare(lab.state)
    return lab


def segment(lab, steps, hist, frames):
    """The loop body of run_lab for ``steps`` steps; returns a dict of seconds: ``total``,
    ``loop`` (inside run_with_contacts: what run_lab books as ``wall_time_s``), ``history``
    (measure + CSV write), ``frames`` (VTU), ``detection`` (broad-phase rebuilds, inside
    loop), plus ``steps`` and ``rebuilds``."""
    every = lab.scene.output.history_every
    c = lab.contacts
    d0, r0 = c.detect_seconds, c.refresh_count
    done = 0
    t_loop = t_hist = t_frames = 0.0
    t0 = time.perf_counter()
    while done < steps:
        n = min(every, steps - done)
        t1 = time.perf_counter()
        run_with_contacts(lab.solver, lab.state, c, n, chunk=n)
        t2 = time.perf_counter()
        done += n
        hist.write(lab.measure(lab.state))
        t3 = time.perf_counter()
        frames.maybe_write(lab.model, lab.state, c)
        t4 = time.perf_counter()
        t_loop += t2 - t1
        t_hist += t3 - t2
        t_frames += t4 - t3
    return {"total": time.perf_counter() - t0, "loop": t_loop, "history": t_hist,
            "frames": t_frames, "detection": c.detect_seconds - d0, "steps": done,
            "rebuilds": c.refresh_count - r0}


def output_costs(lab, tmp):
    """Seconds of one history row (measure + CSV write) and of one VTU frame."""
    from dfem.io.history import HistoryWriter
    from dfem.io.vtu import FrameWriter

    st = lab.state.copy()
    with HistoryWriter(Path(tmp) / "h.csv", lab.columns) as h:
        row = []
        for _ in range(50):
            t0 = time.perf_counter()
            h.write(lab.measure(st))
            row.append(time.perf_counter() - t0)
    w = FrameWriter(Path(tmp) / "frames", every=lab.scene.output.vtu_every)
    frame = []
    for _ in range(4):
        st.step += 1
        t0 = time.perf_counter()
        w.write(lab.model, st, lab.contacts)
        frame.append(time.perf_counter() - t0)
    return min(row), min(frame[1:])  # the first frame pays lazy imports


def full_run(threads=1):
    """One whole default run as ``dfem run`` does it (output, no pictures): (result,
    seconds from the start of the loop to the result, detection seconds, rebuilds)."""
    from dfem.labtests.run import build_test, run_test
    from dfem.scene import load_scene

    # stopped at 2 mm, the length the per-run figures of docs/performance.md are quoted at
    # (a run to the confirmed peak: benchmarks/peak_stop_cost.py)
    lab = build_test(load_scene(SCENE, [f"solver.threads={threads}",
                                        "test.max_shear_displacement=2e-3"]))
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        res = run_test(lab, tmp, progress=False, pictures=False)
        wall = time.perf_counter() - t0
    return res, wall, lab.contacts.detect_seconds, lab.contacts.refresh_count


def main():
    from dfem.io.history import HistoryWriter
    from dfem.io.vtu import FrameWriter

    numba.set_num_threads(1)
    load0 = os.getloadavg()
    lab = build_lab(1)
    run_with_contacts(lab.solver, lab.state, lab.contacts, 3000, chunk=100)  # into the shear
    m = lab.model
    nz = m.zone_count
    parts = Parts(lab.solver, lab.state, lab.contacts)
    names = ("zones", "nodes", "bodies", "contacts", "cycle", "bare", "bare_vec")
    fns = {"zones": parts.zones, "nodes": parts.nodes, "bodies": parts.bodies,
           "contacts": parts.contact, "bare": parts.bare, "bare_vec": parts.bare_vec,
           "cycle": lambda n: (lambda t, k: t * n / k)(*parts.cycle(n))}
    for f in fns.values():  # compile / warm
        f(3)
    parts.detection()
    best = {k: np.inf for k in names}
    best_det = np.inf
    allin = []
    with tempfile.TemporaryDirectory() as tmp:
        hist = HistoryWriter(Path(tmp) / "history.csv", lab.columns)
        frames = FrameWriter(tmp, every=lab.scene.output.vtu_every)
        segment(lab, 200, hist, frames)
        rounds = []  # per round: bare kernels and all-in segment taken back to back
        for r in range(ROUNDS):
            this = {}
            for k in names:
                this[k] = fns[k](PART_STEPS) / PART_STEPS
                best[k] = min(best[k], this[k])
            best_det = min(best_det, parts.detection())
            allin.append(segment(lab, SEGMENT_STEPS, hist, frames))
            g = allin[-1]
            this["all_in"] = (g["loop"] + g["history"]) / g["steps"]
            rounds.append(this)
            print(f"round {r}: " + ", ".join(f"{k} {1e6 * best[k]:.1f}" for k in names)
                  + f" us; all-in {1e6 * g['total'] / g['steps']:.1f} us", flush=True)
        hist.close()
        t_row, t_frame = output_costs(lab, tmp)
    # the least disturbed segment (per cycle, without the VTU frames: they come every
    # vtu_every steps, so a segment holds 3 of them or 2; their cost per cycle is the
    # best frame time spread over vtu_every)
    seg = min(allin, key=lambda g: (g["total"] - g["frames"]) / g["steps"])
    steps_seg = seg["steps"]
    t_frames = t_frame / lab.scene.output.vtu_every
    t_acc = (seg["loop"] + seg["history"]) / steps_seg  # the acceptance figure
    t_all = t_acc + t_frames
    t_loop = seg["loop"] / steps_seg
    rebuilds = sum(g["rebuilds"] for g in allin)
    steps_all = sum(g["steps"] for g in allin)
    every_h = lab.scene.output.history_every
    every_f = lab.scene.output.vtu_every
    det_s = sum(g["detection"] for g in allin)
    split = {
        "zones": best["zones"], "contacts": best["contacts"], "nodes": best["nodes"],
        "bodies": best["bodies"], "detection": det_s / steps_all,
        "history": seg["history"] / steps_seg, "frames": t_frames,
    }
    split["rest"] = t_all - sum(split.values())
    # the reference is the faster of the two bare kernels: the scalar one of bench_zones.py
    # and the vectorised one (dfem's zone pass, branch-free node update), which is
    # faster than the scalar one: "what this machine can do at best"
    bare_best = min(best["bare"], best["bare_vec"])
    # the host's speed drifts over minutes (up to 1.5x in one A/B run), so
    # the best part and the best segment may come from different moments; the ratio of
    # each round (its segment against the bare kernels timed just before it) does not
    per_round = [g["all_in"] / min(g["bare"], g["bare_vec"]) for g in rounds]
    res = {
        "command": ".venv/bin/python benchmarks/bench_cycle.py" + (" --quick" if QUICK else ""),
        "date": time.strftime("%Y-%m-%d %H:%M"),
        "machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(),
                    "numba": numba.__version__, "load_average_start": load0,
                    "load_average_end": os.getloadavg()},
        "specimen": "examples/direct_shear.toml",
        "zones": nz, "nodes": m.node_count, "contacts": lab.contacts.count,
        "blocks": lab.meshed.mesh.block_count, "dt": lab.solver.dt,
        "history_every": every_h, "vtu_every": every_f,
        "rounds": ROUNDS, "part_steps": PART_STEPS, "segment_steps": SEGMENT_STEPS,
        "us_per_cycle": {k: 1e6 * v for k, v in best.items()},
        "detection_us_per_rebuild": 1e6 * best_det,
        "detection_s_in_segments": det_s,
        "rebuilds_in_segments": rebuilds, "segment_cycles": steps_all,
        "history_row_us": 1e6 * t_row, "frame_ms": 1e3 * t_frame,
        "all_in_us_per_cycle": 1e6 * t_acc,
        "all_in_ns_per_zone_cycle": 1e9 * t_acc / nz,
        "bare_ns_per_zone_cycle": 1e9 * bare_best / nz,
        "bare_scalar_ns_per_zone_cycle": 1e9 * best["bare"] / nz,
        "bare_vec_ns_per_zone_cycle": 1e9 * best["bare_vec"] / nz,
        "all_in_over_bare": t_acc / bare_best,
        "all_in_over_bare_scalar": t_acc / best["bare"],
        "all_in_over_bare_per_round": per_round,
        "all_in_over_bare_round_median": float(np.median(per_round)),
        "with_frames_us_per_cycle": 1e6 * t_all,
        "with_frames_ns_per_zone_cycle": 1e9 * t_all / nz,
        "with_frames_over_bare": t_all / bare_best,
        "loop_us_per_cycle": 1e6 * t_loop,
        "loop_ns_per_zone_cycle": 1e9 * t_loop / nz,
        "loop_over_bare": t_loop / bare_best,
        "cycle_over_bare": best["cycle"] / bare_best,
        "split_us_per_cycle": {k: 1e6 * v for k, v in split.items()},
        "split_share": {k: v / t_all for k, v in split.items()},
        "parallel_min_zones": solver_mod.PARALLEL_MIN_ZONES,
    }
    print(json.dumps({k: res[k] for k in ("all_in_us_per_cycle", "all_in_over_bare",
                                          "split_share")}, indent=1), flush=True)
    if not QUICK:
        res["threads"] = threads_compare()
        bare0 = min(parts.bare(PART_STEPS), parts.bare_vec(PART_STEPS)) / PART_STEPS
        run, wall, det_s, nreb = full_run(1)
        bare1 = min(parts.bare(PART_STEPS), parts.bare_vec(PART_STEPS)) / PART_STEPS
        bare = min(bare0, bare1, bare_best)
        res["full_run"] = {
            "cycles": run["cycles"], "wall_s": wall, "loop_wall_time_s": run["wall_time_s"],
            "setup_s": run["setup_time_s"], "detection_s": det_s, "rebuilds": nreb,
            "detection_share": det_s / wall, "peak_shear_stress": run["peak_shear_stress"],
            "us_per_cycle": 1e6 * wall / run["cycles"],
            "ns_per_zone_cycle": 1e9 * wall / run["cycles"] / nz,
            "bare_ns_per_zone_cycle_around": 1e9 * bare / nz,
            "over_bare": wall / run["cycles"] / bare,
            "loop_ns_per_zone_cycle": 1e9 * run["wall_time_s"] / run["cycles"] / nz,
            "loop_over_bare": run["wall_time_s"] / run["cycles"] / bare,
        }
        print(json.dumps(res["full_run"], indent=1), flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(res, indent=1))
    if not QUICK:
        write_table(res)
    return res


def threads_compare():
    """All-in segments on 1 thread, on 2 threads as dfem runs them (serial kernels below
    PARALLEL_MIN_ZONES) and on 2 threads with the parallel kernels forced; interleaved,
    best of rounds [us per cycle]."""
    out = {}
    avail = numba.config.NUMBA_NUM_THREADS
    if avail < 2:
        return {"skipped": "one thread only"}
    from dfem.io.history import HistoryWriter
    from dfem.io.vtu import FrameWriter

    labs = {"1": build_lab(1), "2": build_lab(2), "2_parallel": build_lab(2)}
    old = solver_mod.PARALLEL_MIN_ZONES
    best = {k: np.inf for k in labs}
    n = 1000 if QUICK else 3000
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(3):
            for k, lab in labs.items():
                numba.set_num_threads(2 if k.startswith("2") else 1)
                solver_mod.PARALLEL_MIN_ZONES = 0 if k == "2_parallel" else old
                try:
                    with HistoryWriter(Path(tmp) / f"h{k}.csv", lab.columns) as h:
                        fr = FrameWriter(Path(tmp) / k, every=lab.scene.output.vtu_every)
                        g = segment(lab, n, h, fr)
                finally:
                    solver_mod.PARALLEL_MIN_ZONES = old
                    numba.set_num_threads(1)
                best[k] = min(best[k], g["total"] / g["steps"])
    for k, v in best.items():
        out[f"us_per_cycle_{k}"] = 1e6 * v
    out["speedup_2_threads"] = best["1"] / best["2"]
    out["speedup_2_threads_parallel_kernels"] = best["1"] / best["2_parallel"]
    return out


DOC = ROOT / "docs" / "performance.md"
BEGIN, END = "<!-- bench_cycle:begin -->", "<!-- bench_cycle:end -->"
HEADING = "## Where the cycle time goes: the paper's direct shear specimen"


def write_table(res: dict) -> None:
    mach = res["machine"]
    sp = res["split_us_per_cycle"]
    sh = res["split_share"]
    labels = [("zones", "zone forces (corotational CST, scatter)"),
              ("nodes", "node update (damping, integration, energy books)"),
              ("contacts", "contacts (geometry, law, scatter, rebuild check)"),
              ("bodies", "rigid bodies (box, platen: servo, slaved nodes)"),
              ("detection", "detection (broad-phase rebuilds, spread over the cycles)"),
              ("history", f"history rows (one every {res.get('history_every', 100)} cycles)"),
              ("frames", f"VTU frames (one every {res.get('vtu_every', 2000)} cycles)"),
              ("rest", "the rest (Python between chunks, cache effects)")]
    lines = [BEGIN, "",
             f"Command: `{res['command']}` ({res['date']}; {mach['platform']}, "
             f"{mach['cpu_count']} cores, numba {mach['numba']}, load average at the start / "
             f"end {mach['load_average_start'][0]:.2f} / {mach['load_average_end'][0]:.2f}). "
             f"{res['blocks']} blocks, {res['zones']:,} zones, {res['nodes']:,} nodes, "
             f"{res['contacts']:,} contacts, one thread; best of {res['rounds']} interleaved "
             f"rounds.", "",
             "| part of the cycle | us per cycle | share of the all-in cycle |",
             "|---|---:|---:|"]
    for k, label in labels:
        lines.append(f"| {label} | {sp[k]:.1f} | {100 * sh[k]:.1f} % |")
    lines.append(f"| **all in** (the loop of `dfem run`, VTU frames included) | "
                 f"**{res['with_frames_us_per_cycle']:.1f}** | 100 % |")
    u = res["us_per_cycle"]
    parts = u["zones"] + u["nodes"] + u["contacts"] + u["bodies"]
    lines += ["", f"Per item: zone forces {1e3 * u['zones'] / res['zones']:.1f} ns per "
              f"zone-cycle, node update {1e3 * u['nodes'] / res['nodes']:.1f} ns per "
              f"node-cycle, contacts {1e3 * u['contacts'] / res['contacts']:.1f} ns per "
              f"contact-cycle."]
    lines += ["", f"The compiled step alone (`run_steps`, {res['part_steps']} steps in one call) "
              f"takes {u['cycle']:.1f} us against {parts:.1f} us for its parts timed one by "
              f"one. One broad-phase rebuild takes {res['detection_us_per_rebuild']:.0f} us; "
              f"the all-in segments ({res['segment_cycles']:,} cycles) rebuilt "
              f"{res['rebuilds_in_segments']} times. One history row takes "
              f"{res['history_row_us']:.0f} us, one VTU frame {res['frame_ms']:.1f} ms "
              f"(mostly meshio's zlib compression).", "",
              f"**All-in against the bare kernel** (same zones, same process, best "
              f"segment against best bare run): zones, contacts, detection, servo and history "
              f"rows as `dfem run` runs them cost **{res['all_in_ns_per_zone_cycle']:.1f} ns "
              f"per zone-cycle** against {res['bare_ns_per_zone_cycle']:.1f} ns for the bare "
              f"kernel: **{res['all_in_over_bare']:.2f}x** (target at most 2.5x)"
              + (f"; the bare kernel is the faster of the vectorised one "
                 f"({res['bare_vec_ns_per_zone_cycle']:.1f} ns) and the scalar one of "
                 f"`bench_zones.py` ({res['bare_scalar_ns_per_zone_cycle']:.1f} ns; all in "
                 f"{res['all_in_over_bare_scalar']:.2f}x that one)"
                 if "bare_vec_ns_per_zone_cycle" in res else "")
              + (f". Round by round (each all-in segment against the bare kernels timed just "
                 f"before it, which a drift of the host's speed does not split): median "
                 f"{res['all_in_over_bare_round_median']:.2f}x, range "
                 f"{min(res['all_in_over_bare_per_round']):.2f}-"
                 f"{max(res['all_in_over_bare_per_round']):.2f}x"
                 if "all_in_over_bare_per_round" in res else "")
              + ". With the VTU "
              f"frames as well {res['with_frames_ns_per_zone_cycle']:.1f} ns = "
              f"{res['with_frames_over_bare']:.2f}x; the `run_with_contacts` chunks alone (what "
              f"`result.json` books as `wall_time_s`) {res['loop_ns_per_zone_cycle']:.1f} ns = "
              f"{res['loop_over_bare']:.2f}x; the compiled step alone "
              f"{res['cycle_over_bare']:.2f}x."]
    fr = res.get("full_run")
    if fr:
        lines += ["", f"A whole default run timed once in the same process "
                  f"(`dfem.labtests.run.run_test`, output, no pictures): "
                  f"{fr['cycles']:,} cycles in "
                  f"{fr['wall_s']:.1f} s = {fr['ns_per_zone_cycle']:.1f} ns per zone-cycle, "
                  f"{fr['over_bare']:.2f}x the bare kernel measured just before and after "
                  f"(the loop time `wall_time_s` of `result.json`: "
                  f"{fr['loop_ns_per_zone_cycle']:.1f} ns, {fr['loop_over_bare']:.2f}x); "
                  f"{fr['rebuilds']} broad-phase rebuilds took {fr['detection_s']:.2f} s = "
                  f"{100 * fr['detection_share']:.2f} % of the run; peak shear stress "
                  f"{fr['peak_shear_stress'] / 1e6:.4f} MPa."]
    th = res.get("threads")
    if th and "skipped" not in th:
        lines += ["", f"Threads (all-in segments, interleaved, best of 3): 1 thread "
                  f"{th['us_per_cycle_1']:.1f} us per cycle; 2 threads as dfem runs them "
                  f"(serial kernels below `PARALLEL_MIN_ZONES` = "
                  f"{res['parallel_min_zones']:,} zones) {th['us_per_cycle_2']:.1f} us "
                  f"(speed-up {th['speedup_2_threads']:.2f}); 2 threads with the parallel "
                  f"kernels forced {th['us_per_cycle_2_parallel']:.1f} us (speed-up "
                  f"{th['speedup_2_threads_parallel_kernels']:.2f})."]
    lines += ["", END]
    from docs_section import write_section

    write_section(DOC, BEGIN, END, HEADING, lines)


if __name__ == "__main__":
    if "--table" in sys.argv:  # rewrite the docs table from the saved JSON
        write_table(json.loads(OUT.read_text()))
    else:
        main()
