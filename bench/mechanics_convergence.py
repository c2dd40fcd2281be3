#!/usr/bin/python3
"""Mechanics work-precision (issue 8): the impact cases at 4 resolutions per scheme
variant, each measured against its own Richardson extrapolation, and error against
wall time.

  /usr/bin/python3 bench/mechanics_convergence.py [--cases bar_wall,two_bars,bar_wall_elastic]
        [--variants seed,switch01,... (default: seed,switch01,switch03; the elastic case its own two)] [--resolutions 0.5,1,2,4] [--threads 2]

Writes bench/results/NAME.{jsonl,md,png} (--name, default mechanics_convergence). One run per (case, variant,
resolution): `thermosph run CASE --set sph.resolution=R <variant's --set>` with output
off. Quantities: the outline length and impact-face width of the first body (summary
`outline_*`, robust to stray particles), its peak effective plastic strain, the
viscous loss as a fraction of the initial energy, and for the elastic case the wall
contact time (against 2L/c = 9.344 us).

Reference: Richardson extrapolation from the three finest levels (refinement ratio 2):
p = log2((q2 - q1)/(q3 - q2)), q_inf = q3 + (q3 - q2)/(2^p - 1), reported only where the
two differences have the same sign and 0.3 < p < 4 (else "not asymptotic"). Errors in
the table and plot are against the mean of the variants' extrapolations (the one
converged answer they should share); each variant's own extrapolation is listed too.
Resolution 4 of bar_wall (76 800 particles) takes about 10 minutes on 2 threads.
"""
import argparse
import json
import math
import os
import subprocess
import tempfile
import time

from strain_profile import DISTANCES, errors_of, profile_errors, reference

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "build", "app", "thermosph")
OUT = os.path.join(ROOT, "bench", "results")

VISCOSITY = "mechanics.artificial_viscosity."
SPACING = "mechanics.artificial_stress.onset=spacing"  # Monaghan's (2000) artificial stress, the seed's
CLOSER = "mechanics.artificial_stress.onset=closer"    # only pairs nearer than the spacing (the default)
DEFAULT = [VISCOSITY + "switch=constant", CLOSER]  # written out: the runs say it (since session 15)
# Session 14's default (the results named "default" up to 2026-12-15 morning): the switch, floor 0.2
SWITCH02 = [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.2", CLOSER]
# The constant viscosity alpha = beta = 1 where a case sets the switch's floor (which
# switch = "constant" refuses): the switch held at its ceiling, floor 1.
AT_CEILING = [VISCOSITY + "alpha_min=1.0"]
VARIANTS = {
    # the program's defaults (constant alpha = beta = 1, artificial stress 0.3 on closer pairs), as the cases ship
    "default": DEFAULT,
    "switch02_closer": SWITCH02,
    "switch02_corrected": SWITCH02 + ["mechanics.kernel_correction=true"],
    "switch02_wc2": SWITCH02 + ["sph.kernel=wendland_c2"],
    # the seed paper's settings: constant alpha = beta = 1, Monaghan's artificial stress 0.3, cubic spline
    "seed": [VISCOSITY + "switch=constant", SPACING],
    "switch01": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.1", SPACING],
    "switch03": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.3", SPACING],
    # the switch without the artificial stress
    "switch_noas": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0",
                    "mechanics.artificial_stress.epsilon=0"],
    "switch01_noas": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.1",
                      "mechanics.artificial_stress.epsilon=0"],
    "seed_noas": [VISCOSITY + "switch=constant", "mechanics.artificial_stress.epsilon=0"],
    "constant05": [VISCOSITY + "switch=constant", VISCOSITY + "alpha=0.5", VISCOSITY + "beta=0.5", SPACING],
    "seed_corrected": [VISCOSITY + "switch=constant", "mechanics.kernel_correction=true", SPACING],
    "seed_wc2": [VISCOSITY + "switch=constant", "sph.kernel=wendland_c2", SPACING],
    "switch03_wc2": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.3", "sph.kernel=wendland_c2",
                     SPACING],
    # the artificial stress on closer pairs with other floors and strengths
    "seed_closer": [VISCOSITY + "switch=constant", CLOSER],
    "switch01_closer": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.1", CLOSER],
    "switch01_closer015": [VISCOSITY + "switch=morris_monaghan", VISCOSITY + "alpha_min=0.1", CLOSER,
                           "mechanics.artificial_stress.epsilon=0.15"],
    "default_corrected": DEFAULT + ["mechanics.kernel_correction=true"],
    # The seed cases ship cfl 0.6 since session 16 (so "default" runs at 0.6 from then on);
    # the results up to 2026-12-23 named "default" ran at 0.3, the then shipped value.
    "default_cfl06": DEFAULT + ["mechanics.cfl=0.6"],
    "default_cfl03": DEFAULT + ["mechanics.cfl=0.3"],
    # XSPH transport smoothing (Monaghan 1989; 0.5 in Gray, Monaghan & Swift 2001)
    "default_xsph025": DEFAULT + ["mechanics.xsph=0.25"],
    "default_xsph05": DEFAULT + ["mechanics.xsph=0.5"],
    "default_wc2": DEFAULT + ["sph.kernel=wendland_c2"],
    # The total-Lagrangian scheme: its own case files (cases/<case>_tl.toml: repulsive wall, two_bars as
    # its symmetric half, the switch with no floor), as shipped; and with the constant viscosity alpha = beta = 1
    # (the switch held at its ceiling: floor 1; the case's alpha_min refuses switch = "constant").
    "tl": [],
    "tl_constant": AT_CEILING,
    # both schemes on the kinematic wall (a frictionless unilateral constraint, session 18) instead of
    # the case's own wall (bar_wall_ul: its first wall, the ghost wall; bar_wall_tl: the repulsive one)
    "tl_kinematic": ['wall.0.kind="kinematic"'],
    # the face held on a symmetry plane (mirror images: frictionless, and it holds tension),
    # the FE reference's second wall model (bench/fe_reference); results/tl_walls.md
    "tl_symmetry": ['wall.0.kind="symmetry"'],
    # The held-face cases (cases/<case>_tl_held.toml: bar_wall_tl with its wall a symmetry plane,
    # two_bars_tl as its half behind the contact plane; h = 1.1 spacings), as shipped and with h = 1.3
    "held": [],
    "held_h13": ["sph.h_factor=1.3"],
    # The rigid ghost wall of the total-Lagrangian scheme (cases/<case>.toml as shipped: mirror images
    # while the wall pushes, let go at lift-off; two_bars as its half on the contact plane; h = 1.1)
    "ghost": [],
    "ghost_h13": ["sph.h_factor=1.3"],
    # the face let go column by column where its push turns into a pull (release = "local")
    "ghost_local": ['wall.0.release="local"'],
    # the shipped cases with the constant viscosity (the switch held at its ceiling alpha = beta = 1)
    # and with the Wendland C2 kernel (session 21: the work-precision of the shipped scheme)
    "ghost_constant": AT_CEILING,
    "ghost_wc2": ["sph.kernel=wendland_c2"],
    "ghost_wc4": ["sph.kernel=wendland_c4"],
    "default_kinematic": DEFAULT + ['wall.0.kind="kinematic"'],
    # the elastic case's own settings (switch, no floor, no artificial stress), and with the constant form
    "elastic_case": [],
    "elastic_constant": AT_CEILING,
}
QUANTITIES = ["outline_length_m", "outline_face_width_m", "max_effective_plastic_strain", "viscous_fraction",
              "contact_s"]


def run(case, variant, resolution, threads):
    with tempfile.TemporaryDirectory() as d:
        # Output off, but for the cases with an FE strain profile the last state (an
        # interval past the end: the first and the final snapshot only).
        output = ["output.vtk=true", "output.interval=1"] if case in DISTANCES else ["output.vtk=false"]
        # The shipped cases (cases/<case>.toml) are the total-Lagrangian ghost-wall ones since
        # session 21; the updated-Lagrangian files are cases/<case>_ul.toml.
        suffix = ("_tl" if variant.startswith("tl") else "_tl_held" if variant.startswith("held") else
                  "" if variant.startswith("ghost") else "_ul")
        scene = case + suffix + ".toml"
        args = [EXE, "run", os.path.join(ROOT, "cases", scene), "--out", d, "-q", "--threads",
                str(threads), "--set", "sph.resolution=%g" % resolution]
        for o in output:
            args += ["--set", o]
        for s in VARIANTS[variant]:
            args += ["--set", s]
        t0 = time.time()
        r = subprocess.run(args, capture_output=True, text=True)
        wall = time.time() - t0
        s = json.load(open(os.path.join(d, "summary.json")))
        profile = profile_errors(d, case) if case in DISTANCES and r.returncode == 0 else {}
    b = s["bodies"][0]
    row = {"case": case, "variant": variant, "resolution": resolution, "threads": threads, "particles": s["particles"],
           "steps": s["steps"], "wall_s": wall, "status": s["status"], "exit": r.returncode,
           "particle_steps_per_s": s["particle_steps_per_second"],
           "outline_length_m": b["outline_length_m"], "outline_face_width_m": b["outline_face_width_m"],
           "final_length_m": b["final_length_m"], "impact_face_width_m": b["impact_face_width_m"],
           "max_effective_plastic_strain": b["max_effective_plastic_strain"],
           "viscous_fraction": s["energy_J_per_m"]["viscous_fraction_of_initial"],
           "artificial_stress_fraction": s["energy_J_per_m"].get("artificial_stress_fraction_of_initial", 0.0),
           "max_abs_energy_drift": s["max_abs_energy_drift"],
           "contact_s": (s.get("wall_contact") or {}).get("duration_s")}
    row.update(profile)  # profile_mm, profile_rms_error, profile_max_error (bench/strain_profile.py)
    return row


def richardson(values):
    """values at resolutions r, 2r, 4r (finest last) -> (q_inf, p) or (None, p)."""
    q1, q2, q3 = values
    if None in values:
        return None, None
    d1, d2 = q2 - q1, q3 - q2
    if d1 == 0 or d2 == 0 or (d1 > 0) != (d2 > 0):
        return None, None
    p = math.log2(d1 / d2)
    if not 0.3 < p < 4.0:
        return None, p
    return q3 + d2 / (2.0 ** p - 1.0), p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", default="bar_wall,two_bars,bar_wall_elastic")
    ap.add_argument("--variants", default=None,
                    help="default: seed,switch01,switch03 (bar_wall_elastic: elastic_case,elastic_constant)")
    ap.add_argument("--resolutions", default="0.5,1,2,4")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs under 10 s repeated this many times, the shortest wall time kept (the results "
                         "are the same bytes: only the timing noise differs)")
    ap.add_argument("--rows", help="re-report from existing jsonl files (comma-separated) instead of running; "
                                   "a (case, variant, resolution) given twice keeps the later file's row")
    ap.add_argument("--name", default="mechanics_convergence", help="output file stem in bench/results")
    ap.add_argument("--reference", default="",
                    help="external references replacing the extrapolations, quantity=value,... (e.g. the FE "
                         "values of bench/fe_reference: outline_length_m=0.024418,outline_face_width_m=0.00869)")
    a = ap.parse_args()
    external = {k: float(v) for k, v in (kv.split("=") for kv in a.reference.split(",") if kv)}
    os.makedirs(OUT, exist_ok=True)
    resolutions = [float(x) for x in a.resolutions.split(",")]
    rows = []
    if a.rows:
        by_key = {}
        for f in a.rows.split(","):
            for l in open(f):
                r = json.loads(l)
                by_key[(r["case"], r["variant"], r["resolution"])] = r
        rows = list(by_key.values())
    else:
        with open(os.path.join(OUT, a.name + ".jsonl"), "w") as log:
            for case in a.cases.split(","):
                if a.variants:
                    variants = a.variants.split(",")
                else:
                    variants = (["elastic_case", "elastic_constant"] if case == "bar_wall_elastic" else
                                ["seed", "switch01", "switch03"])
                for variant in variants:
                    for res in resolutions:
                        row = run(case, variant, res, a.threads)
                        for _ in range(a.repeat - 1 if row["wall_s"] < 10.0 else 0):
                            again = run(case, variant, res, a.threads)
                            if again["wall_s"] < row["wall_s"]:
                                row = again
                        print(json.dumps(row), flush=True)
                        log.write(json.dumps(row) + "\n")
                        log.flush()
                        rows.append(row)
    report(rows, a.name, external)


def pareto_front(points):
    """(cost, error, key) triples -> the keys no other point beats in both (ties kept)."""
    return {k for c, e, k in points
            if not any(c2 <= c and e2 <= e and (c2 < c or e2 < e) for c2, e2, _ in points)}


def report(rows, name, external=None):
    lines = ["# Mechanics work-precision", "",
             "Generated by `bench/mechanics_convergence.py`. Error: relative to the mean of the variants'",
             "Richardson extrapolations (three finest levels); p: observed order of each variant.",
             "Wall times: one run each (or the shortest of --repeat runs) on the shared 2-core machine: compare them loosely.", ""]
    plot = {}
    thread_label = "/".join(str(t) for t in sorted({r.get("threads", 2) for r in rows}))
    for case in dict.fromkeys(r["case"] for r in rows):
        crow = [r for r in rows if r["case"] == case and r["exit"] == 0]
        for r in crow:  # profile errors from the stored SPH values against the FE jsonl as it is now
            if r.get("profile_mm"):
                r.update(errors_of(r["profile_mm"], case))
        variants = list(dict.fromkeys(r["variant"] for r in crow))
        qs = [q for q in QUANTITIES if any(r.get(q) for r in crow)]  # skip all-zero / absent ones
        if case != "bar_wall_elastic":
            qs = [q for q in qs if q != "contact_s"]
        extrap = {}
        for v in variants:
            vr = sorted([r for r in crow if r["variant"] == v], key=lambda r: r["resolution"])
            for q in qs:
                extrap[(v, q)] = richardson([r[q] for r in vr[-3:]]) if len(vr) >= 3 else (None, None)
        ref = {}
        for q in qs:
            vals = [extrap[(v, q)][0] for v in variants if extrap[(v, q)][0] is not None]
            ref[q] = sum(vals) / len(vals) if vals else None
        if case == "bar_wall_elastic":
            ref["contact_s"] = 2 * 25e-3 / 5351.0  # 1D theory, 2L/c
        elif external:
            ref.update({q: v for q, v in external.items() if q in qs})
            lines += ["External references (not extrapolated): " +
                      ", ".join("%s = %.6g" % kv for kv in external.items()), ""]
        lines += ["## " + case, "", "| quantity | " + " | ".join(
            "%s: q_inf (p)" % v for v in variants) + " | reference |", "|---|" + "---|" * (len(variants) + 1)]
        for q in qs:
            cells = []
            for v in variants:
                qi, p = extrap[(v, q)]
                cells.append("%.5g (%.2f)" % (qi, p) if qi is not None else
                             ("not asymptotic (p %.2f)" % p if p is not None else "n/a"))
            lines.append("| %s | %s | %s |" % (q, " | ".join(cells), "%.5g" % ref[q] if ref[q] is not None else "n/a"))
        # The errors the Pareto fronts are drawn for: the face width against the reference,
        # the centre-line strain profile against the FE (bench/strain_profile.py),
        def width_error(r):
            if not ref.get("outline_face_width_m") or r.get("outline_face_width_m") is None:
                return None
            return abs(r["outline_face_width_m"] - ref["outline_face_width_m"]) / abs(ref["outline_face_width_m"])
        # and the largest of the length, width and peak-strain errors (issue 8's target: all
        # three within 2% at the seed resolution)
        def worst_error(r):
            qs3 = ["outline_length_m", "outline_face_width_m", "max_effective_plastic_strain"]
            if any(not ref.get(q) or r.get(q) is None for q in qs3):
                return None
            return max(abs(r[q] - ref[q]) / abs(ref[q]) for q in qs3)
        metrics = {"width": width_error, "profile": lambda r: r.get("profile_rms_error"), "worst": worst_error}
        if case == "bar_wall_elastic":  # nothing should be lost: the loss is the error
            metrics = {"loss": lambda r: r["viscous_fraction"]}
        fronts = {m: pareto_front([(r["wall_s"], f(r), i) for i, r in enumerate(crow) if f(r) is not None])
                  for m, f in metrics.items()}
        has_profile = any(r.get("profile_rms_error") is not None for r in crow)
        lines += ["", "| variant | particles | wall s | p-steps/s | " + " | ".join(("%s" if q == "viscous_fraction" else "%s err") % q for q in qs) +
                  (" | strain profile rms err (vs FE)" if has_profile else "") + " | energy drift | on the front |",
                  "|---|---|---|---|" + "---|" * (len(qs) + 2 + has_profile)]
        order = sorted(range(len(crow)), key=lambda i: (variants.index(crow[i]["variant"]), crow[i]["resolution"]))
        for i in order:
            r = crow[i]
            errs = []
            for q in qs:
                if q == "viscous_fraction":  # shown as the value itself: the target is 0
                    errs.append("%.4f" % r[q])
                elif ref.get(q) is None or r.get(q) is None:
                    errs.append("")
                else:
                    errs.append("%.2f%%" % (100 * abs(r[q] - ref[q]) / abs(ref[q])))
            if has_profile:
                errs.append("%.1f%%" % (100 * r["profile_rms_error"]) if r.get("profile_rms_error") is not None else "")
            on = ", ".join(m for m in metrics if i in fronts[m])
            lines.append("| %s | %d | %.1f | %.3g | %s | %.1e | %s |" % (r["variant"], r["particles"], r["wall_s"],
                                                                        r["particle_steps_per_s"], " | ".join(errs),
                                                                        r["max_abs_energy_drift"], on))
            for m, f in metrics.items():
                if f(r) is not None:
                    plot.setdefault(case, {}).setdefault(m, {}).setdefault(r["variant"], []).append((r["wall_s"], f(r)))
        for m in metrics:
            plot.setdefault(case, {}).setdefault(m, {})["_front"] = [(crow[i]["wall_s"], metrics[m](crow[i]))
                                                                      for i in fronts[m]]
        if has_profile:
            lines += ["", "Strain profile on the centre line (distance from the face, mm: SPH value), "
                      "FE mean of the two wall models: " +
                      ", ".join("%g: %.3f" % (d, v[0]) for d, v in sorted(reference(case).items())), ""]
            for i in order:
                r = crow[i]
                if r.get("profile_mm"):
                    lines.append("- %s %d: " % (r["variant"], r["particles"]) +
                                 ", ".join("%s: %.3f" % kv for kv in r["profile_mm"].items()))
        # The settings at the case's own resolution (1: the particle count it ships): which
        # variants no other beats there in both wall time and error. The fronts above span the
        # resolutions, where a coarser run whose error happens to be as small can lead.
        seed = [i for i, r in enumerate(crow) if r["resolution"] == 1.0]
        if seed:
            lines += ["", "At the case's own resolution (%d particles), the variants on each front: " %
                      crow[seed[0]]["particles"] + "; ".join(
                          "%s: %s" % (m, ", ".join(sorted(crow[i]["variant"] for i in pareto_front(
                              [(crow[i]["wall_s"], f(crow[i]), i) for i in seed if f(crow[i]) is not None]))))
                          for m, f in metrics.items())]
        failed = [r for r in rows if r["case"] == case and r["exit"] != 0]
        for r in failed:
            lines.append("")
            lines.append("- %s at resolution %g: exit %d (%s)" % (r["variant"], r["resolution"], r["exit"], r["status"]))
        lines.append("")
    open(os.path.join(OUT, name + ".md"), "w").write("\n".join(lines) + "\n")
    print("\n".join(lines))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    labels = {"width": "impact-face width, relative error vs " + ("reference" if external else "extrapolation"),
              "profile": "centre-line plastic strain, rms error vs FE",
              "worst": "largest of length, width, peak-strain errors",
              "loss": "energy lost to viscosity, fraction of the impact energy"}
    panels = [(case, m, series) for case, by_metric in plot.items() for m, series in by_metric.items()]
    fig, axes = plt.subplots(1, max(1, len(panels)), figsize=(5 * max(1, len(panels)), 4), squeeze=False)
    for ax, (case, m, series) in zip(axes[0], panels):
        for v, pts in series.items():
            if v == "_front":
                continue
            pts.sort()
            ax.loglog([p[0] for p in pts], [max(p[1], 1e-6) for p in pts], "o-", label=v)
        front = sorted(series.get("_front", []))
        if front:
            ax.loglog([p[0] for p in front], [max(p[1], 1e-6) for p in front], "k--", lw=1, label="Pareto front")
        ax.set_title(case, fontsize=10)
        ax.set_xlabel("wall time, s (%s thread%s per run)" % (thread_label, "" if thread_label == "1" else "s"))
        ax.set_ylabel(labels[m], fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, name + ".png"), dpi=120)


if __name__ == "__main__":
    main()
