"""The Markdown report of ``dfem paper`` (``report.md``): how it was made, the UCS
calibration, and one table per direct shear study beside the paper's statement."""

from __future__ import annotations

import json
import math
from pathlib import Path

from dfem.studies.paper_scenes import DS_STUDIES, PAPER, settings
from dfem.studies.provenance import made_with, stamp


def _velocity_text(s: dict) -> str:
    v, ref = s["direct_shear_velocity"], s.get("direct_shear_velocity_reference_stress")
    if ref is None:
        return f"{v:g} m/s"
    p = s.get("direct_shear_velocity_exponent")
    if p is None or p == 0.5:
        return f"{v:g} m/s x sqrt(normal stress / {ref / 1e6:g} MPa)"
    return f"{v:g} m/s x (normal stress / {ref / 1e6:g} MPa)^{p:g}"


def _approach_text(va, v) -> str:
    if va is None or va <= v:
        return ""
    return f" after a {va:g} m/s approach to the first flaw failure"


def _loading_flag(loading: str) -> str:
    return "" if loading == "platen" else f" --normal-loading {loading}"


def _loading_text(loading: str) -> str:
    if loading == "traction":
        return ("the direct shear normal stress as a traction on the specimen's top (a"
                " stress boundary, `--normal-loading traction`)")
    if loading == "tilting_platen":
        return ("the direct shear normal stress held by the template's servo platen, free"
                " to rotate (`--normal-loading tilting_platen`)")
    return "the direct shear normal stress held by the template's servo platen"


def write_outputs(results: dict, out: Path, commit: str | None = None) -> dict:
    """Stamp ``results`` with this dfem's version and commit (:func:`provenance.stamp`)
    and write ``results.json`` and ``report.md`` into ``out``."""
    stamp(results, commit)
    (out / "results.json").write_text(json.dumps(results, indent=2, default=float) + "\n")
    (out / "report.md").write_text(report(results))
    return results


def report(results: dict) -> str:
    """The Markdown report of a ``dfem paper`` run: how it was made, the UCS calibration,
    the peak count and one section per direct shear study."""
    st, ck = results["studies"], results["checks"]
    s = results.get("settings") or settings()
    n_seeds = s.get("seeds", 1)
    lines = _report_head(results, s, n_seeds)
    if "ucs" in st:
        lines += _ucs_section(st["ucs"], ck["ucs"])
    if "peaks" in ck:
        lines += _peaks_text(ck["peaks"])
    for name in DS_STUDIES:
        if name not in st:
            continue
        lines += _study_section(name, st[name], ck, n_seeds, results.get("against"))
    return "\n".join(lines) + "\n"


def _report_head(results: dict, s: dict, n_seeds: int) -> list[str]:
    """The command that made the report, the properties and settings, and its caveats."""
    lines = ["# dfem reproduction of the seed paper's studies", "", made_with(results), ""]
    lines.append(
        f"Made by `dfem paper{' --quick' if results['quick'] else ''}"
        + _loading_flag(s.get("normal_loading", "platen"))
        + "".join(f" --set {x}" for x in s.get("sets", [])) +
        f"{f' --seeds {n_seeds}' if n_seeds > 1 else ''}` in"
        f" {results['wall_time_s']:.0f} s. Table 1 properties (E = 4.5 GPa, flaw friction 37°,"
        " tensile strength 1.1 MPa, kn = 40 GPa/m, ks = 20 GPa/m, aperture 0.1 mm, 7 mm"
        " blocks); 30° for sections 6-8. dfem's choices where the paper is silent: Poisson's"
        " ratio 0.2, density 1200 kg/m³, direct shear specimen 100 x 50 mm, UCS specimen"
        " 50 x 100 mm, the shear box and platens of the templates, "
        + _loading_text(s.get("normal_loading", "platen"))
        + ("." if results["quick"] else
           "; numerical settings of the example scenes: direct shear"
           f" {s['direct_shear_zone_size'] * 1e3:g} mm zones at {_velocity_text(s)} to"
           f" {s['direct_shear_max_shear_displacement'] * 1e3:g} mm, UCS"
           f" {s['ucs_zone_size'] * 1e3:g} mm zones at {s['ucs_platen_velocity']:g} m/s"
           + _approach_text(s.get("ucs_approach_velocity"), s["ucs_platen_velocity"])
           + ","
           f" {s['lloyd_iterations']} Lloyd steps, mass scaling"
           f" {'on' if s['mass_scaling'] else 'off'}.")
    )
    if results.get("run_cache") is not None:
        from dfem.studies.runcache import report_text

        lines += ["", report_text(results)]
    if results.get("runs_reused"):
        lines += [
            "",
            f"{results['runs_reused']} of the {results['runs']} direct shear runs were read"
            " back from an earlier run into this folder (`--reuse`: the same scene and dfem"
            " version), so the time above is not the cost of the whole reproduction.",
        ]
    if n_seeds > 1:
        lines += [
            "",
            f"Every direct shear point ran on {n_seeds} tessellations (the example's"
            f" seed and the next {n_seeds - 1}); the tables and figures give the mean and the"
            " standard deviation over them, and the checks use the mean. The UCS calibration"
            " ran on the example's seed.",
        ]
    if results["quick"]:
        lines += [
            "",
            "**Quick mode**: coarse blocks and short runs; the numbers only show the"
            " pipeline works, they are not the study's results.",
        ]
    return lines


def _ucs_section(u: dict, c: dict) -> list[str]:
    """The UCS calibration of the flaw cohesion against the paper's."""
    lines = []
    lines += [
        "",
        "## UCS calibration of the flaw cohesion (section 5, Figs. 7-8)",
        "",
        f"> Paper: {PAPER['ucs']}",
        "",
        "![cohesion-UCS](ucs/calibration.png)",
        "",
        *([f"Not calibrated: {u['error']}", ""] if "error" in u else []),
        "| flaw cohesion [MPa] | UCS [MPa] |",
        "|---|---|",
    ]
    lines += [f"| {e['value'] * 1e-6:.3f} | {e['ucs'] * 1e-6:.3f} |" for e in u["evaluations"]]
    if u.get("converged"):
        lines += [
            "",
            f"dfem: the cohesion for UCS = 4.1 MPa is {c['calibrated_cohesion'] * 1e-6:.3f}"
            f" MPa (UCS {c['ucs'] * 1e-6:.3f} MPa, {100 * c['ucs_error']:.2f} % from the"
            f" target); the paper found 1.2 MPa."
            + (
                ""
                if abs(c["calibrated_cohesion"] - 1.2e6) < 0.1e6
                else f" dfem disagrees with the paper by"
                f" {100 * (c['calibrated_cohesion'] / 1.2e6 - 1):+.0f} %."
            ),
        ]
    else:
        ev = u["evaluations"]
        at12 = [e for e in ev if abs(e["value"] - 1.2e6) < 1.0]
        lines += [
            "",
            "dfem disagrees with the paper: no flaw cohesion gives UCS = 4.1 MPa in dfem."
            + (f" At the paper's 1.2 MPa dfem's UCS is {at12[0]['ucs'] * 1e-6:.3f} MPa."
               if at12 else "")
            + (f" Lowering the cohesion towards 0 leaves the UCS at"
               f" {min(e['ucs'] for e in ev) * 1e-6:.3f} MPa or more: the broken Voronoi"
               " assembly carries that load by friction and interlocking alone"
               " (docs/verification.md, UCS of a broken Voronoi assembly)."
               if ev else ""),
        ]
    return lines


def _peaks_text(pc: dict) -> list[str]:
    """How many direct shear runs reach a peak, and what * marks."""
    lines = []
    lines += [
        "",
        f"**{pc['peaked']} of the {pc['entries']} direct shear runs reach a peak**"
        " (a lasting post-peak drop of 5 % or a residual plateau within 2 % over 1 mm,"
        " docs/labtests.md \"The peak\"). In the tables a value marked * is from a run"
        " (or, with several seeds, a mean that includes a run) with no peak: its maximum"
        " up to `max_shear_displacement`, not a strength; the runs are listed under"
        " each table.",
    ]
    return lines


def _study_section(name: str, study: list[dict], ck: dict, n_seeds: int,
                   against: dict | None = None) -> list[str]:
    """One direct shear study: the paper's statement, the figure, the peak table, the
    caveats of its runs and dfem's checks (beside the ``--against`` run's)."""
    lines = []
    lines += [
        "",
        f"## {name.replace('_', ' ').capitalize()}",
        "",
        f"> Paper: {PAPER[name]}",
        "",
        f"![{name}]({name}.png)",
        "",
    ]
    sn = study[0]["table"]["normal_stress"]
    many = max(study[0]["table"]["runs"]) > 1
    lines.append("| case | " + " | ".join(f"{s * 1e-6:.2f} MPa" for s in sn) + " |")
    lines.append("|---|" + "---|" * len(sn))
    for s in study:
        t = s["table"]
        nopeak = {r["normal_stress"] for r in s["rows"] if not r.get("peak_reached", True)}
        lines.append(
            f"| {s['label']} | "
            + " | ".join(f"{p * 1e-6:.3f}" + (f" ± {d * 1e-6:.3f}" if many else "")
                         + ("*" if x in nopeak else "")
                         for x, p, d in zip(t["normal_stress"], t["peak_mean"],
                                            t["peak_std"], strict=True))
            + " |"
        )
    lines.append("")
    lines.append(
        "Peak shear stress [MPa] at each normal stress"
        + (f": mean ± standard deviation over {max(study[0]['table']['runs'])}"
           " seeds." if many else ".")
    )
    for s in study:
        if s.get("same_runs_as"):
            # study/label: the run folder relative to the report (it lies beside it)
            rel = "/".join(Path(s["same_runs_as"]).parts[-2:])
            lines.append(f"{s['label']}: the same scene as `{rel}`, run once.")
        # the entries whose result carries a caveat, by the row flag that marks it
        for flag, what in (
            ("peak_reached", "no peak (no lasting drop or residual plateau up to"
                             " `max_shear_displacement`; its maximum is reported)"),
            ("consolidation_settled", "**the consolidation did not settle** (its step"
                                      " cap was reached; the run's result.json has the"
                                      " warning)"),
        ):
            bad = [r for r in s["rows"] if not r.get(flag, True)]
            if bad:
                lines.append(
                    f"{s['label']}: {what} at "
                    + ", ".join(f"{r['normal_stress'] * 1e-6:.2f}"
                                + (f" (seed {r['seed']})" if many else "") for r in bad)
                    + " MPa."
                )
    if name in ck:
        lines += _checks_table(name, sn, ck, against)
    if name == "persistence":
        lines += _k_order_text(study, n_seeds, ck.get(name, {}))
    return lines


def _k_order_text(study: list[dict], n_seeds: int, check: dict) -> list[str]:
    """The persistence check in words: at which normal stresses a higher k carries more
    than a lower one, with the two values, what a single tessellation can tell, and (with
    several) which tessellations are not ordered on their own."""
    order = sorted(study, key=lambda s: float(s["label"][1:]))
    sn = order[0]["table"]["normal_stress"]
    bad = []
    for j, stress in enumerate(sn):
        for lo, hi in zip(order[:-1], order[1:], strict=True):
            a, b = lo["table"]["peak_mean"][j], hi["table"]["peak_mean"][j]
            if b > a:
                bad.append(f"at {stress * 1e-6:.2f} MPa {hi['label']} carries {b * 1e-6:.3f}"
                           f" MPa, more than {lo['label']} ({a * 1e-6:.3f} MPa)")
    each = [f"seed {seed} at " + ", ".join(f"{x * 1e-6:.2f}" for x, ok
                                         in zip(sn, flags, strict=True) if not ok) + " MPa"
            for seed, flags in check.get("strength_falls_with_k_each_seed", {}).items()
            if not all(flags)]
    alone = (f" On its own, not every tessellation is ordered: {'; '.join(each)}."
             if each else "")
    if not bad:
        return ["", "The strength falls as k rises at every normal stress"
                + (" (the means over the tessellations)." if n_seeds > 1 else ".") + alone]
    what = "the means over the tessellations" if n_seeds > 1 else "this tessellation"
    out = ["", f"The strength does not fall with k everywhere on {what}: "
           + "; ".join(bad) + "." + alone]
    if n_seeds == 1:
        out[-1] += (" This run used one tessellation, and a gap between two k that"
                    " is smaller than the spread between tessellations can invert on one of"
                    " them: `dfem paper --seeds N --only persistence` gives the mean over N"
                    " (docs/setups.md, \"The four-seed trends\").")
    return out


#: the bounds the checks are read against (the fidelity acceptance of docs/setups.md)
K1_BOUND = 0.02  # k = 1: peak within 2 % of sigma_n tan 30
SPREAD_BOUND = 0.05  # block sizes 5-11 mm: within 5 % of each other


def _check_rows(name: str, sn: list, c: dict) -> list[tuple[str, str, str]]:
    """(check, bound, measured with its verdict) for one run's checks of study ``name``."""
    mpa = " / ".join(f"{x * 1e-6:.2f}" for x in sn)

    def falls(flags):
        bad = [f"{x * 1e-6:.2f}" for x, ok in zip(sn, flags, strict=True) if not ok]
        return (f"at {len(sn) - len(bad)} of {len(sn)} stresses"
                + (f" (not at {', '.join(bad)} MPa): fails" if bad else ": holds"))

    rows = []
    if name == "persistence":
        if "k1_peak_over_normal" in c:
            err = [r / math.tan(math.radians(30.0)) - 1.0 for r in c["k1_peak_over_normal"]]
            ok = all(abs(e) <= K1_BOUND for e in err)
            rows.append((f"k = 1: peak / (sigma_n tan 30) - 1 at {mpa} MPa",
                         f"within {K1_BOUND * 100:g} %",
                         " / ".join(f"{e * 100:+.1f} %" for e in err)
                         + (": holds" if ok else ": fails")))
        if "strength_falls_with_k_per_stress" in c:
            rows.append(("strength falls as k rises", "at every stress",
                         falls(c["strength_falls_with_k_per_stress"])))
    elif name == "tensile_strength":
        g = c["gap_MPa"][0]
        rows.append((f"T = 1.0 above T = 0.5 MPa at {sn[0] * 1e-6:.2f} MPa", "> 0",
                     f"{g:+.3f} MPa" + (": holds" if g > 0 else ": fails")))
    elif name == "block_size":
        sp = c["relative_spread"]
        rows.append((f"spread of the block sizes, (max - min) / mean, at {mpa} MPa",
                     f"within {SPREAD_BOUND * 100:g} %",
                     " / ".join(f"{v * 100:.0f} %" for v in sp)
                     + (": holds" if max(sp) <= SPREAD_BOUND else ": fails")))
    return rows


def _checks_table(name: str, sn: list, ck: dict, against: dict | None) -> list[str]:
    """dfem's checks of one study as a table, beside the ``--against`` run's when its
    results carry them."""
    mine = _check_rows(name, sn, ck[name])
    other = (against or {}).get("checks", {}).get(name)
    if not mine:
        return []
    if other is None:
        head = ["| dfem's check | bound | measured |", "|---|---|---|"]
        return ["", *head, *(f"| {a} | {b} | {m} |" for a, b, m in mine)]
    theirs = {a: m for a, _b, m in _check_rows(name, sn, other)}
    n0, n1 = against["names"]
    head = [f"| dfem's check | bound | {n0} | {n1} |", "|---|---|---|---|"]
    return ["", *head, *(f"| {a} | {b} | {m} | {theirs.get(a, 'not run')} |"
                         for a, b, m in mine)]
