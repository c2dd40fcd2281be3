#!/usr/bin/env python3
"""The Taylor bars axisymmetric and in 3D, and the 3D cost per particle-step.

  --compare: cases/taylor_copper.toml axisymmetric and revolved into 3D
             (--set scene.geometry=3d) at matched spacing (sph.resolution 0.5: dx = 0.2 mm,
             2 592 / 131 544 particles; --resolutions to change), to 80 us; the 3D bar as
             its quarter behind two symmetry planes (--revolve, default quarter: 32 886
             particles at 0.2 mm, the same answer to round-off as the whole): final length,
             impact-face diameter (extreme-particle and outline), peak plastic strain,
             energy drift, wall time, particle-steps per second.
  --scaling: the revolved bar for a short time (--scaling-time, 2 us) at sph.resolution
             0.25 / 0.5 / 1 (16 848 / 131 544 / 1 045 872 particles), VTK off: wall time per
             particle-step and peak memory (bytes per particle, from the child's max RSS).
  --time-step: the axisymmetric bar at each of --resolutions and each CFL number of --cfls
             (mechanics.cfl): the time-discretisation error (each run against the smallest
             CFL at its resolution) next to the spatial one (resolution against resolution at
             the smallest CFL), and the wall time: which CFL the case can afford.
Writes bench/results/taylor_bars.jsonl (one line per run) and prints Markdown tables.
Usage: /usr/bin/python3 bench/taylor_bars.py [--compare] [--scaling] [--time-step] [--threads 2]
"""
import argparse
import json
import os
import resource
import subprocess
import tempfile
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ap = argparse.ArgumentParser()
ap.add_argument("--exe", default=os.path.join(root, "build", "app", "thermosph"))
ap.add_argument("--case", default="taylor_copper.toml")
ap.add_argument("--compare", action="store_true")
ap.add_argument("--scaling", action="store_true")
ap.add_argument("--time-step", action="store_true")
ap.add_argument("--cfls", default="0.15,0.3,0.6,0.9", help="comma list for --time-step")
ap.add_argument("--resolutions", default="0.5", help="comma list for --compare")
ap.add_argument("--revolve", default="quarter", choices=("full", "half", "quarter"),
                help="how much of the 3D bar --compare builds")
ap.add_argument("--scaling-resolutions", default="0.25,0.5,1.0")
ap.add_argument("--scaling-time", type=float, default=2e-6)
ap.add_argument("--threads", type=int, default=2)
ap.add_argument("--out", default=os.path.join(root, "bench", "results", "taylor_bars.jsonl"))
args = ap.parse_args()


def run(sets, vtk=True):
    """One run in a fresh process; returns its summary and the child's peak RSS (bytes)."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [args.exe, "run", os.path.join(root, "cases", args.case), "--out", out, "-q",
               "--threads", str(args.threads)]
        for s in sets + ([] if vtk else ["output.vtk=false"]):
            cmd += ["--set", s]
        before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
        start = time.time()
        subprocess.run(cmd, check=True)
        rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024
        summary = json.load(open(os.path.join(out, "summary.json")))
        summary["_elapsed_s"] = time.time() - start
        # ru_maxrss of the children is the largest so far: it belongs to this run only
        # if it grew (runs go from small to large).
        summary["_max_rss_bytes"] = rss if rss > before * 1024 else None
        return summary


def record(kind, geometry, resolution, s, cfl=None):
    b = s["bodies"][0]
    row = {
        "kind": kind, "case": args.case, "geometry": geometry, "revolve": s.get("revolve"),
        "resolution": resolution, "cfl": cfl,
        "particles": s["particles"], "steps": s["steps"], "simulated_time_s": s["simulated_time_s"],
        "wall_time_s": s["wall_time_s"], "particle_steps_per_second": s["particle_steps_per_second"],
        "final_length_m": b["final_length_m"], "outline_length_m": b.get("outline_length_m"),
        "impact_face_diameter_m": b.get("impact_face_diameter_m"),
        "outline_face_diameter_m": b.get("outline_face_diameter_m"),
        "max_effective_plastic_strain": b["max_effective_plastic_strain"],
        "max_abs_energy_drift": s["max_abs_energy_drift"],
        "viscous_fraction": s.get("energy_J", {}).get("viscous_fraction_of_initial"),
        "max_rss_bytes": s["_max_rss_bytes"], "threads": s["threads"], "status": s["status"],
    }
    with open(args.out, "a") as f:
        f.write(json.dumps(row) + "\n")
    return row


if args.compare:
    rows = []
    for res in [float(r) for r in args.resolutions.split(",")]:
        for geometry in ("axisymmetric", "3d"):
            sets = ["sph.resolution=%g" % res] + (["scene.geometry=3d", 'scene.revolve="%s"' % args.revolve]
                                                  if geometry == "3d" else [])
            rows.append(record("compare", geometry, res, run(sets)))
    print("| geometry | resolution | particles | length (mm) | outline length | face diameter (mm) | outline "
          "diameter | peak eps_p | drift | wall (s) | particle-steps/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %g | %d | %.3f | %.3f | %.3f | %.3f | %.2f | %.2f%% | %.1f | %.3g |" % (
            r["geometry"], r["resolution"], r["particles"], 1e3 * r["final_length_m"], 1e3 * r["outline_length_m"],
            1e3 * r["impact_face_diameter_m"], 1e3 * r["outline_face_diameter_m"], r["max_effective_plastic_strain"],
            100 * r["max_abs_energy_drift"], r["wall_time_s"], r["particle_steps_per_second"]))

if args.scaling:
    rows = []
    for res in [float(r) for r in args.scaling_resolutions.split(",")]:
        s = run(["scene.geometry=3d", "sph.resolution=%g" % res,
                 "scene.end_time=%g" % args.scaling_time], vtk=False)
        rows.append(record("scaling", "3d", res, s))
    base = rows[0]["wall_time_s"] / (rows[0]["particles"] * rows[0]["steps"])
    print("| particles | steps | wall (s) | ns per particle-step | vs smallest | particle-steps/s | bytes/particle |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        per = r["wall_time_s"] / (r["particles"] * r["steps"])
        mem = "%.0f" % (r["max_rss_bytes"] / r["particles"]) if r["max_rss_bytes"] else "n/a"
        print("| %d | %d | %.2f | %.0f | %.2f | %.3g | %s |" % (r["particles"], r["steps"], r["wall_time_s"], 1e9 * per,
                                                               per / base, r["particle_steps_per_second"], mem))

if args.time_step:
    rows = []
    cfls = sorted(float(c) for c in args.cfls.split(","))
    resolutions = [float(r) for r in args.resolutions.split(",")]
    for res in resolutions:
        for cfl in cfls:
            s = run(["sph.resolution=%g" % res, "mechanics.cfl=%g" % cfl])
            rows.append(record("time_step", "axisymmetric", res, s, cfl))
    keys = ("final_length_m", "outline_length_m", "impact_face_diameter_m", "outline_face_diameter_m",
            "max_effective_plastic_strain")

    def rel(a, b):
        return 100.0 * (a - b) / b

    print("Time-step error: each run against the smallest CFL (%g) at its resolution." % cfls[0])
    print("| resolution | particles | CFL | steps | length mm | outline length | face diameter mm | outline "
          "diameter | peak eps_p | drift | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ref = next(q for q in rows if q["resolution"] == r["resolution"] and q["cfl"] == cfls[0])
        cells = ["%.3f (%+.2f%%)" % (1e3 * r[k], rel(r[k], ref[k])) if k != keys[-1] else
                 "%.2f (%+.1f%%)" % (r[k], rel(r[k], ref[k])) for k in keys]
        print("| %g | %d | %g | %d | %s | %.2f%% | %.1f |" % (r["resolution"], r["particles"], r["cfl"], r["steps"],
                                                          " | ".join(cells), 100 * r["max_abs_energy_drift"],
                                                          r["wall_time_s"]))
    base = [q for q in rows if q["cfl"] == cfls[0]]
    for coarse, fine in zip(base, base[1:]):
        print("Spatial, resolution %g against %g at CFL %g: %s" % (
            coarse["resolution"], fine["resolution"], cfls[0],
            ", ".join("%s %+.2f%%" % (k, rel(coarse[k], fine[k])) for k in keys)))
