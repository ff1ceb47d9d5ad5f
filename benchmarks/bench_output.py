"""Cost of the VTU/PVD frames against the solver, on the paper's direct shear specimen.

100 mm x 50 mm, 7 mm Voronoi blocks, the example's zones (examples/direct_shear.toml), built by
the direct shear template. Measures 2000 solver steps (the default ``output.vtu_every``)
after a JIT warm-up, then one frame (zones + contacts VTU + run.pvd rewrite), best of 5,
and the end-of-run pictures once. Writes benchmarks/results/output.json.

Run: ``.venv/bin/python benchmarks/bench_output.py``
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def main() -> dict:
    import numba

    from dfem.io.render import write_run_pictures
    from dfem.io.vtu import FrameWriter
    from dfem.labtests.direct_shear import build
    from dfem.mechanics.contact.driver import run_with_contacts
    from dfem.scene import load_scene

    scene = load_scene(ROOT / "examples/direct_shear.toml")
    lab = build(scene)
    every = scene.output.vtu_every
    run_with_contacts(lab.solver, lab.state, lab.contacts, 200, chunk=200)  # JIT warm-up
    t0 = time.perf_counter()
    run_with_contacts(lab.solver, lab.state, lab.contacts, every, chunk=every)
    t_steps = time.perf_counter() - t0
    frames = []
    with tempfile.TemporaryDirectory() as tmp:
        w = FrameWriter(tmp, every=every)
        first = lab.state.step + 1
        for _ in range(5):
            lab.state.step += 1  # a new file name each time, as in a run
            t0 = time.perf_counter()
            w.write(lab.model, lab.state, lab.contacts)
            frames.append(time.perf_counter() - t0)
        sizes = {p.name: p.stat().st_size for p in sorted((Path(tmp) / "vtu").iterdir())
                 if p.name.endswith(f"_{first:06d}.vtu")}
        t0 = time.perf_counter()
        pics = write_run_pictures(tmp, lab.model, lab.state, lab.contacts, None, "direct_shear")
        t_pics = time.perf_counter() - t0
    frame = min(frames)
    out = {
        "specimen": f"examples/direct_shear.toml (100 x 50 mm, 7 mm blocks,"
                    f" {scene.mesh.zone_size * 1e3:g} mm zones)",
        "zones": int(lab.model.zone_count), "nodes": int(lab.model.node_count),
        "blocks": int(lab.model.block_count), "contacts": int(lab.contacts.count),
        "threads": int(numba.get_num_threads()), "vtu_every": every,
        "steps_time_s": t_steps, "step_time_us": 1e6 * t_steps / every,
        "frame_write_s_best_of_5": frame,
        "frame_write_s_all": frames,  # the first one includes the lazy imports (meshio)
        "frame_over_steps_ratio": frame / t_steps, "frame_bytes": sizes,
        "pictures_s": t_pics, "pictures": sorted(k for k, v in pics.items() if v),
    }
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "output.json").write_text(json.dumps(out, indent=2) + "\n")
    print(f"{out['zones']} zones, {out['contacts']} contacts: {every} steps "
          f"{t_steps:.3f} s, one frame {frame * 1e3:.1f} ms -> ratio "
          f"{100 * out['frame_over_steps_ratio']:.2f} % if written at once (dfem run writes"
          f" them on a writer thread: benchmarks/vtu_thread.py); pictures "
          f"{t_pics:.1f} s")
    return out


if __name__ == "__main__":
    main()
