#!/usr/bin/python3
"""Benchmarks and studies of the seed cases (never part of ctest).

usage: /usr/bin/python3 bench/seed_cases.py [--pysph] [--quick] [--resolution-only] [--pysph-only] [--speed-only] [--tl | --ul | --two-bars] [--whole]  -> bench/results/*.csv

- speed: both seed cases on 1 and 2 threads, OMP wait policy thermosph's default
  (passive) and active, best and median of 3,
  also with a competing busy process on one core ("loaded"), as wall time and
  particle-steps/s (plane strain, full output as a user runs it);
- resolution: bar_wall at 1200, 4800, 19200 particles (final length, face width,
  corner displacement, max effective plastic strain);
- --pysph: the PySPH 1.0b1 peer (../shared/peers/pysph_wall.py, j2 model, serial)
  on the same machine in the same session, for a side-by-side speed ratio against
  cases/bar_wall.toml as shipped (the total-Lagrangian scheme on its rigid ghost wall
  since session 21; pysph_side_by_side.csv); with --tl against cases/bar_wall_tl.toml
  (its repulsive wall; pysph_side_by_side_tl.csv), with --ul against cases/bar_wall_ul.toml
  (the updated-Lagrangian scheme; pysph_side_by_side_ul.csv). The files up to session 20:
  pysph_side_by_side.csv was the updated-Lagrangian bar_wall, _tl_ghost.csv the ghost wall.
  --two-bars: cases/two_bars.toml against ../shared/peers/pysph_twobars.py
  (pysph_side_by_side_two_bars.csv); --whole: the case's whole simulated time instead of
  the first 5 us (file name + _whole).
"""
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXE = os.path.join(ROOT, "build", "app", "thermosph")
OUT = os.path.join(ROOT, "bench", "results")
FLAGS = {"--pysph", "--quick", "--resolution-only", "--pysph-only", "--speed-only", "--tl", "--ul", "--two-bars", "--whole"}
if "-h" in sys.argv[1:] or "--help" in sys.argv[1:]:
    print(__doc__)
    sys.exit(0)
unknown = [a for a in sys.argv[1:] if a not in FLAGS]
if unknown:  # a mistyped flag must not start the full study (and overwrite its results)
    sys.exit("seed_cases.py: unknown option %s; expected some of %s" % (unknown[0], " ".join(sorted(FLAGS))))
os.makedirs(OUT, exist_ok=True)
quick = "--quick" in sys.argv


def run_case(case, threads, policy, sets=(), load=False):
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ)
        if policy != "default":
            env["OMP_WAIT_POLICY"] = policy  # "default": thermosph's own choice (passive)
        hog = subprocess.Popen(["/usr/bin/python3", "-c", "while True: pass"]) if load else None
        try:
            args = [EXE, "run", os.path.join(ROOT, "cases", case + ".toml"), "--out", d, "-q", "--threads", str(threads)]
            for s in sets:
                args += ["--set", s]
            subprocess.run(args, check=True, env=env)
        finally:
            if hog:
                hog.kill()
        s = json.load(open(os.path.join(d, "summary.json")))
        with open(os.path.join(d, "history.csv")) as f:
            last = list(csv.DictReader(f))[-1]
        s["corner_ux"] = float(last["corner_ux"])
        s["corner_uy"] = float(last["corner_uy"])
        s["corner_eps_p"] = float(last["corner_eps_p"])
        s["centre_eps_p"] = float(last["centre_eps_p"])
        return s


rows = []
only = "--resolution-only" in sys.argv or "--pysph-only" in sys.argv
for case in ([] if only else ["bar_wall", "two_bars"]):
    for load in [False, True]:
        for policy in ["default", "active"]:
            for threads in [1, 2]:
                # best of 3: these machines are shared and noisy
                runs = [run_case(case, threads, policy, load=load) for _ in range(3)]
                s = min(runs, key=lambda r: r["wall_time_s"])
                rows.append(dict(case=case, threads=threads, wait_policy=policy, loaded=load, particles=s["particles"],
                                 steps=s["steps"], wall_s=round(s["wall_time_s"], 3),
                                 wall_s_median=round(sorted(r["wall_time_s"] for r in runs)[1], 3),
                                 particle_steps_per_s=round(s["particle_steps_per_second"])))
                print(rows[-1], flush=True)
if rows:
    with open(os.path.join(OUT, "speed.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=rows[0].keys())
        w.writeheader()
        w.writerows(rows)

res = []
for r in ([] if "--pysph-only" in sys.argv or "--speed-only" in sys.argv else [0.5, 1.0] if quick else [0.5, 1.0, 2.0]):
    s = run_case("bar_wall", 2, "default", sets=["sph.resolution=%g" % r, "output.vtk=false"])
    b = s["bodies"][0]
    res.append(dict(resolution=r, particles=s["particles"], steps=s["steps"], wall_s=round(s["wall_time_s"], 2),
                    final_length_mm=round(b["final_length_m"] * 1e3, 4),
                    face_width_mm=round(b["impact_face_width_m"] * 1e3, 4),
                    corner_ux_mm=round(s["corner_ux"] * 1e3, 4), corner_uy_mm=round(s["corner_uy"] * 1e3, 4),
                    max_eps_p=round(b["max_effective_plastic_strain"], 4),
                    centre_eps_p=round(s["centre_eps_p"], 4), corner_eps_p=round(s["corner_eps_p"], 4),
                    energy_drift=round(s["max_abs_energy_drift"], 5)))
    print(res[-1], flush=True)
if res:
    with open(os.path.join(OUT, "resolution_bar_wall.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=res[0].keys())
        w.writeheader()
        w.writerows(res)

if "--pysph" in sys.argv or "--pysph-only" in sys.argv:
    # --two-bars: seed case 3.1 against pysph_twobars.py (5400 particles; thermosph runs the
    # left bar on the contact plane, 2700); --whole: the cases' whole simulated time (35 us,
    # 20 us) instead of the first 5 us, whose set-up weighs in a short run.
    two_bars = "--two-bars" in sys.argv
    peer = os.path.join(ROOT, "..", "shared", "peers", "pysph_twobars.py" if two_bars else "pysph_wall.py")
    peer_particles = 5400 if two_bars else 5017
    with tempfile.TemporaryDirectory() as d:
        tf = ("20e-6" if two_bars else "35e-6") if "--whole" in sys.argv else "5e-6"
        # first call compiles (cached afterwards); then best of 3 timed runs, like ours
        times = []
        for attempt in range(4):
            t0 = time.time()
            r = subprocess.run(["/usr/bin/python3", peer, "--model", "j2", "--tf", tf, "--disable-output", "-d", d],
                               capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
            elapsed = time.time() - t0
            if r.returncode != 0:  # a failed peer run must not become a speed figure
                sys.exit("PySPH run failed (exit %d; is python3-pysph installed?):\n%s" % (r.returncode, r.stderr[-2000:]))
            took = [l for l in r.stdout.splitlines() if "Run took" in l]
            if attempt > 0:
                times.append(float(took[-1].split()[2]) if took else elapsed)
        secs = min(times)
        steps = round(float(tf) / 1e-8)
        ps = peer_particles * steps / secs
    # like for like: PySPH runs with --disable-output, so thermosph writes no VTK here
    # (history/energy tables are still written); best of 3
    same = ["scene.end_time=" + tf, "output.vtk=false"]
    case = "bar_wall_ul" if "--ul" in sys.argv else "bar_wall_tl" if "--tl" in sys.argv else "bar_wall"
    if two_bars:
        case = "two_bars"
    ours = min((run_case(case, 1, "default", sets=same) for _ in range(3)), key=lambda r: r["wall_time_s"])
    ours2 = min((run_case(case, 2, "default", sets=same) for _ in range(3)), key=lambda r: r["wall_time_s"])
    row = dict(simulated_time_s=tf, pysph_particles=peer_particles, pysph_steps=steps, pysph_s=round(secs, 2), pysph_particle_steps_per_s=round(ps),
               thermosph_particles=ours["particles"], thermosph_steps=ours["steps"], thermosph_s=round(ours["wall_time_s"], 2),
               thermosph_particle_steps_per_s=round(ours["particle_steps_per_second"]),
               ratio_serial=round(ours["particle_steps_per_second"] / ps, 1),
               thermosph_2threads_particle_steps_per_s=round(ours2["particle_steps_per_second"]),
               ratio_2threads_vs_pysph_serial=round(ours2["particle_steps_per_second"] / ps, 1))
    print(row, flush=True)
    name = "pysph_side_by_side" + ("_two_bars" if two_bars else case[len("bar_wall"):])
    name += "_whole" if "--whole" in sys.argv else ""
    with open(os.path.join(OUT, name + ".csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=row.keys())
        w.writeheader()
        w.writerow(row)
