#!/usr/bin/env python3
"""Cost of the coupling, measured in one run (ratios only: the machine is shared).

bar_wall vs bar_wall_thermal (same mechanics, 4800 particles, 35 us) best of N,
the coupled run with each heat solver (KLU, Jacobi-PCG, Jacobi-SPGMR), and the
wall time of impact_then_cooling's 1 s cooling phase. Writes
bench/results/coupled_cost.csv and prints a Markdown table.
Usage: /usr/bin/python3 bench/coupled_cost.py [--repeat 3] [--exe build/app/thermosph]
"""
import argparse
import json
import os
import subprocess
import tempfile

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ap = argparse.ArgumentParser()
ap.add_argument("--repeat", type=int, default=3)
ap.add_argument("--exe", default=os.path.join(root, "build", "app", "thermosph"))
ap.add_argument("--baseline-exe", help="an older thermosph build: bar_wall and two_bars are timed with both")
ap.add_argument("--mechanics-only", action="store_true", help="only the mechanics-only comparison with --baseline-exe")
args = ap.parse_args()


def run(case, sets=(), exe=None):
    with tempfile.TemporaryDirectory() as out:
        cmd = [exe or args.exe, "run", os.path.join(root, "cases", case), "--out", out, "-q", "--set", "output.vtk=false"]
        for s in sets:
            cmd += ["--set", s]
        subprocess.run(cmd, check=True)
        return json.load(open(os.path.join(out, "summary.json")))


if args.baseline_exe:
    # Mechanics-only scenes must not pay for the coupling: same cases, old and new
    # binary, interleaved, best of N.
    best_m = {}
    for rep in range(args.repeat):
        for case in ("bar_wall.toml", "two_bars.toml"):
            for label, exe in (("baseline", args.baseline_exe), ("current", args.exe)):
                w = run(case, exe=exe)["wall_time_s"]
                best_m[(case, label)] = min(w, best_m.get((case, label), 1e300))
    print("| case | baseline (s) | current (s) | current / baseline |")
    print("|---|---|---|---|")
    for case in ("bar_wall.toml", "two_bars.toml"):
        b, c = best_m[(case, "baseline")], best_m[(case, "current")]
        print("| %s | %.3f | %.3f | %.3f |" % (case, b, c, c / b))
    if args.mechanics_only:
        raise SystemExit(0)

rows = []
configs = [("bar_wall.toml", ()), ("bar_wall_thermal.toml", ("thermal.solver=\"cvode_pcg\"",)),
           ("bar_wall_thermal.toml", ("thermal.solver=\"cvode_klu\"",)),
           ("bar_wall_thermal.toml", ("thermal.solver=\"cvode_spgmr\"",)),
           ("bar_wall_thermal.toml", ("coupling.skip_ratio=10",))]  # auto: conduction skipped
best = {}
for rep in range(args.repeat):
    for case, sets in configs:  # interleaved, so drifts in machine load hit every config alike
        s = run(case, sets)
        key = case + " " + " ".join(sets)
        conduction = [t["seconds"] for t in s["plan_timing"] if t["step"].startswith("heat conduction")]
        heating = [t["seconds"] for t in s["plan_timing"] if t["step"].startswith("adiabatic")]
        entry = (s["wall_time_s"], sum(conduction), sum(heating), s.get("thermal", {}).get("max_temperature_K", 0.0))
        if key not in best or entry[0] < best[key][0]:
            best[key] = entry
cool = min((run("impact_then_cooling.toml") for _ in range(args.repeat)), key=lambda s: s["wall_time_s"])
base = best["bar_wall.toml "][0]
print("| run | wall (s), best of %d | ratio to bar_wall | conduction step (s) | heating step (s) | max T (K) |" % args.repeat)
print("|---|---|---|---|---|---|")
with open(os.path.join(root, "bench", "results", "coupled_cost.csv"), "w") as f:
    f.write("run,wall_s,ratio,conduction_s,heating_s,max_temperature_K\n")
    for key, (wall, cond, heat, tmax) in best.items():
        print("| %s | %.3f | %.3f | %.3f | %.3f | %.2f |" % (key, wall, wall / base, cond, heat, tmax))
        f.write("%s,%.4f,%.4f,%.4f,%.4f,%.3f\n" % (key, wall, wall / base, cond, heat, tmax))
    ph = {p["name"]: p for p in cool["phases"]}
    print("impact_then_cooling: impact phase %.3f s wall (ended at t = %.3g s by %s), cooling phase to 1 s: %.3f s wall, %d CVODE steps"
          % (ph["impact"]["wall_time_s"], ph["impact"]["end_s"], ph["impact"]["ended_by"], ph["cooling"]["wall_time_s"],
             cool["heat_solver"]["steps"]))
    f.write("impact_then_cooling cooling phase,%.4f,,,,%.3f\n" % (ph["cooling"]["wall_time_s"], cool["thermal"]["max_temperature_K"]))
