#!/usr/bin/python3
"""Cost per particle-step and memory per particle of the explicit mechanics against size.

    /usr/bin/python3 bench/mechanics_scaling.py [--resolutions 1,2,4,8,14.43] [--threads 1,2] [--case bar_wall]
                                                [--bin PATH] [--name STEM] [--repeat N]

Runs build/bench/mechanics_passes on cases/CASE.toml (bar_wall; bar_wall_tl for the
total-Lagrangian scheme, into mechanics_scaling_bar_wall_tl.{csv,md}) at each resolution (4800 particles
at 1; 14.43 gives about 1e6), one process per run (its peak RSS is its own, read by
/usr/bin/time), a few steps after the start of the impact, best block of 3, and writes
bench/results/mechanics_scaling.{csv,md}. The ratio to the smallest size is the number the
issue asks for: flat means the cost per particle-step does not grow with size.
--bin runs another build's mechanics_passes (an A/B against it), --name writes
bench/results/STEM.{csv,md} instead.
--repeat N runs the whole list of sizes N times over, interleaved (size 1, size 2, ...,
size 1, size 2, ...), and keeps each size's least time with the spread of its N: on a
shared host whose speed swings by 30-50% within minutes (2026-12-24), one run per size
compares a fast minute with a slow one.
"""
import csv
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "build", "bench", "mechanics_passes")
OUT = os.path.join(ROOT, "bench", "results")


FLAGS = ("--resolutions", "--threads", "--case", "--bin", "--name", "--repeat")


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


if "--help" in sys.argv or "-h" in sys.argv:
    print(__doc__)
    sys.exit(0)
for i, a in enumerate(sys.argv[1:]):
    if a.startswith("-") and a not in FLAGS:
        sys.exit("mechanics_scaling.py: unknown option %s (--help lists them)" % a)
BIN = arg("--bin", BIN)
resolutions = [float(r) for r in arg("--resolutions", "1,2,4,8,14.43").split(",")]
threads = [int(t) for t in arg("--threads", "1,2").split(",")]
case = arg("--case", "bar_wall")
stem = arg("--name", "mechanics_scaling" + ("" if case == "bar_wall" else "_" + case))
repeat = int(arg("--repeat", "1"))
if repeat < 1:
    sys.exit("mechanics_scaling.py: --repeat must be >= 1")
runs = {}  # (threads, resolution) -> the rows of its runs
for t, r in [(t, r) for _ in range(repeat) for t in threads for r in resolutions]:
    particles_guess = 4800 * r * r
    steps = max(3, int(2e6 / particles_guess))  # ~2e6 particle-steps per block
    cmd = ["/usr/bin/time", "-f", "RSS %M", BIN, os.path.join(ROOT, "cases", case + ".toml"),
           "--set", "sph.resolution=%g" % r, "--warm", "2e-7", "--blocks", "3", "--steps", str(steps)]
    env = dict(os.environ, OMP_NUM_THREADS=str(t))  # waits: thermosph's choice unless set
    p = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if p.returncode != 0:
        sys.exit("mechanics_passes failed at resolution %g:\n%s" % (r, p.stderr[-2000:]))
    n = int(re.search(r"^(\d+) particles", p.stdout, re.M).group(1))
    best = float(re.search(r"([\d.]+) ns  best block", p.stdout).group(1))
    rss_kb = int(re.search(r"RSS (\d+)", p.stderr).group(1))
    waits = re.search(r"waits: ([^(:\n]+)", p.stdout).group(1).strip()  # spin / passive / as set by the user
    row = dict(threads=t, waits=waits, resolution=r, particles=n, steps_per_block=steps, ns_per_particle_step=best,
               particle_steps_per_s=round(1e9 / best), peak_rss_mb=round(rss_kb / 1024, 1),
               bytes_per_particle=round(rss_kb * 1024 / n))
    runs.setdefault((t, r), []).append(row)
    print(row, flush=True)
rows = []
for t in threads:
    for r in resolutions:
        mine = runs[(t, r)]
        row = dict(min(mine, key=lambda x: x["ns_per_particle_step"]))
        row["runs"] = len(mine)
        row["ns_slowest_run"] = max(x["ns_per_particle_step"] for x in mine)
        rows.append(row)
os.makedirs(OUT, exist_ok=True)
with open(os.path.join(OUT, stem + ".csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=rows[0].keys())
    w.writeheader()
    w.writerows(rows)
with open(os.path.join(OUT, stem + ".md"), "w") as f:
    f.write(case + ", best block of 3, no output; waits per row: thermosph's choice (spin on an idle machine)"
            " unless OMP_WAIT_POLICY/GOMP_SPINCOUNT were set; %d run(s) per size, interleaved: the least, and the"
            " slowest run's best block\n\n" % repeat)
    f.write("| threads | waits | particles | ns per particle-step | vs smallest | particle-steps/s | peak RSS (MB) | bytes per particle | slowest run (ns) |\n")
    f.write("|---|---|---|---|---|---|---|---|---|\n")
    for t in threads:
        mine = [r for r in rows if r["threads"] == t]
        for r in mine:
            f.write("| %d | %s | %d | %.1f | %.2f | %.3g | %.1f | %d | %.1f |\n" % (
                t, r["waits"], r["particles"], r["ns_per_particle_step"], r["ns_per_particle_step"] / mine[0]["ns_per_particle_step"],
                r["particle_steps_per_s"], r["peak_rss_mb"], r["bytes_per_particle"], r["ns_slowest_run"]))
print(open(os.path.join(OUT, stem + ".md")).read())
