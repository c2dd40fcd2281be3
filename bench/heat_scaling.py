#!/usr/bin/python3
"""Heat-solver scaling study: heat_plate at 10k / 100k / 1M particles (2D) and the
unit cube at 10k / 100k particles (3D), each implicit solver against the explicit
method at its stability limit. Writes bench/results/heat_solvers_driver.{csv,md,jsonl}.

  /usr/bin/python3 bench/heat_scaling.py [--sizes 10k,100k,1m] [--cube 22,46]
                                         [--skip klu] [--exe build/bench/heat_scaling]

Error (2D): max |T - T_ref| over the particles at t = 200 s, T_ref from AMG-PCG at
rtol 1e-10 / atol 1e-8 K on the same particles (so it measures the time integration
and linear solves, not the spatial error, which all solvers share). 3D: max error
against the exact Fourier mode. The explicit method at 1M particles runs 1/200 of
the simulated time and its wall time is scaled by 200 (its cost per simulated
second is constant); its error there is not measured.
Peak memory: the process's maximum resident set (one process per run).
Each run uses the runtime settings thermosph itself runs with (heat_scaling calls the
program's apply_runtime_defaults: passive OpenMP waits, huge pages for malloc) unless
OMP_WAIT_POLICY / GLIBC_TUNABLES are set: on the 2-core VM the passive policy makes the
AMG path 10-50% slower than a spinning runtime, so the figures are what a user sees.
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RESOLUTION = {"10k": "1", "100k": "3.16", "1m": "10"}


def run(exe, args, log, timeout=None):
    cmd = [exe] + args
    print("$", " ".join(cmd), flush=True)
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        print(f"timed out after {timeout} s", flush=True)
        return None
    if out.returncode != 0:
        print(out.stderr, file=sys.stderr)
        raise SystemExit(f"failed: {' '.join(cmd)}")
    row = json.loads(out.stdout.strip().splitlines()[-1])
    log.write(json.dumps(row) + "\n")
    log.flush()
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="10k,100k,1m")
    ap.add_argument("--cube", default="22,46")
    ap.add_argument("--skip", default="", help="comma-separated solver labels to skip")
    ap.add_argument("--exe", default=os.path.join(ROOT, "build/bench/heat_scaling"))
    ap.add_argument("--out", default=os.path.join(ROOT, "bench/results"))
    ap.add_argument("--timeout", type=float, default=300.0, help="per 3D run, s")
    a = ap.parse_args()
    skip = set(s for s in a.skip.split(",") if s)
    solvers = [
        ("auto", ["--solver", "auto"]),
        ("cholmod", ["--solver", "cvode_cholmod"]),
        ("amg_pcg", ["--solver", "cvode_pcg", "--preconditioner", "amg"]),
        ("jacobi_pcg", ["--solver", "cvode_pcg", "--preconditioner", "jacobi"]),
        ("klu", ["--solver", "cvode_klu"]),
        ("explicit", ["--solver", "explicit"]),
    ]
    rows = []
    os.makedirs(a.out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp, open(os.path.join(a.out, "heat_solvers_driver.jsonl"), "w") as log:
        for size in [s for s in a.sizes.split(",") if s]:
            scene = ["--scene", os.path.join(ROOT, "cases/heat_plate.toml"), "--set",
                     "sph.resolution=" + RESOLUTION[size]]
            ref = os.path.join(tmp, f"ref_{size}.bin")
            r = run(a.exe, scene + ["--solver", "cvode_pcg", "--preconditioner", "amg", "--rtol", "1e-10",
                                    "--atol", "1e-8", "--save", ref], log)
            r.update(case="heat_plate", label="reference")
            rows.append(r)
            for label, args in solvers:
                if label in skip or (label == "klu" and size != "10k"):
                    continue  # KLU: 349 s at 100k (issue 11), 560 s per factorisation at 1M (heat_scaling_klu.log)
                extra = ["--compare", ref]
                if label == "explicit" and size == "1m":
                    extra = ["--fraction", "0.005"]
                r = run(a.exe, scene + args + extra, log)
                r.update(case="heat_plate", label=label)
                rows.append(r)
            # AMG-PCG at the tolerance that matches forward Euler's error (measured 3.3e-5 K
            # at 100k; at 1M extrapolated to 3.3e-6 K, error proportional to dt ~ dx^2).
            tight = {"100k": ["--rtol", "4e-8", "--atol", "4e-6"], "1m": ["--rtol", "1e-8", "--atol", "1e-6"]}
            if size in tight and "amg_pcg" not in skip:
                r = run(a.exe, scene + ["--solver", "cvode_pcg", "--preconditioner", "amg"] + tight[size] +
                        ["--compare", ref], log)
                r.update(case="heat_plate", label="amg_pcg_equal_error")
                rows.append(r)
        for cells in [c for c in a.cube.split(",") if c]:
            for label, args in solvers:
                if label in skip or label == "klu":
                    continue  # KLU in 3D: 108 s at 10k (README), unfinished after 400 s at 100k (issue 11)
                r = run(a.exe, ["--cube", cells, "--atol", "1e-8"] + args, log, timeout=a.timeout)
                if r is None:
                    rows.append(dict(case="cube_3d", label=label, particles=int(cells) ** 3, dimension=3, solver=label,
                                     run_s=float("nan"), run_full_s=float("nan"), fraction=1, factorisations=0,
                                     factorisation_s=0.0, peak_rss_mb=float("nan"), reason=f"timeout {a.timeout} s"))
                    continue
                r.update(case="cube_3d", label=label)
                rows.append(r)
    keys = ["case", "label", "particles", "dimension", "nonzeros", "solver", "relative_tolerance", "steps",
            "linear_setups", "linear_iterations", "nonlinear_iterations", "rhs_evaluations", "factorisations",
            "factorisation_s", "retargets", "retarget_s", "preconditioner_solves", "preconditioner_s", "build_s", "run_s",
            "run_full_s", "fraction", "max_error_vs_reference_K", "max_error_vs_exact", "peak_rss_mb", "reason"]
    with open(os.path.join(a.out, "heat_solvers_driver.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)
    # Markdown: per case and size, wall time, speed-up over explicit, error, memory.
    lines = ["OMP_WAIT_POLICY=%s, 2 threads unless OMP_NUM_THREADS says otherwise" % os.environ.get("OMP_WAIT_POLICY", "passive"), "",
             "| case | particles | solver | wall s | vs explicit | max error | setups (s) | peak MB |",
             "|---|---|---|---|---|---|---|---|"]
    explicit = {(r["case"], r["particles"]): r["run_full_s"] for r in rows if r["label"] == "explicit"}
    for r in rows:
        if r["label"] == "reference":
            continue
        e = explicit.get((r["case"], r["particles"]))
        speed = f"{e / r['run_full_s']:.1f}x" if e and r["label"] != "explicit" else ""
        err = r.get("max_error_vs_reference_K", r.get("max_error_vs_exact"))
        err = f"{err:.2e}" if err is not None else "(not run)"
        wall = f"{r['run_full_s']:.2f}" + (" (scaled)" if r["fraction"] != 1 else "")
        lines.append(f"| {r['case']} | {r['particles']} | {r['label']} | {wall} | {speed} | {err} | "
                     f"{r['factorisations']} ({r['factorisation_s']:.2f}) | {r['peak_rss_mb']:.0f} |")
    with open(os.path.join(a.out, "heat_solvers_driver.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
