#!/usr/bin/python3
"""bench/results/heat_work_precision.csv -> bench/results/heat_work_precision.png

Left: time-integration error (against a reference with the same operator) versus
wall time; right: total error against the exact solution versus wall time. One
colour per solver, one marker per resolution."""
import csv
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "results")
rows = list(csv.DictReader(open(os.path.join(here, "heat_work_precision.csv"))))
colours = {"cvode_klu": "tab:blue", "cvode_spgmr": "tab:green", "cvode_pcg_jacobi": "tab:purple", "explicit": "tab:red"}
markers = {"32": "o", "64": "s", "128": "^", "256": "D"}
fig, ax = plt.subplots(1, 2, figsize=(12, 4.8))
for solver in colours:
    for nx in markers:
        sel = [r for r in rows if r["solver"] == solver and r["nx"] == nx]
        if not sel:
            continue
        w = [float(r["wall_s"]) for r in sel]
        label = "%s, %s particles" % (solver, sel[0]["particles"])
        ax[0].loglog(w, [max(float(r["time_error_vs_reference"]), 1e-16) for r in sel], marker=markers[nx],
                     color=colours[solver], label=label)
        ax[1].loglog(w, [float(r["rms_error_vs_exact"]) for r in sel], marker=markers[nx], color=colours[solver])
ax[0].set(xlabel="wall time (s)", ylabel="RMS time-integration error (relative)",
          title="work-precision: time error (same SPH operator)")
ax[1].set(xlabel="wall time (s)", ylabel="RMS error vs exact (relative)", title="total error (spatial floor)")
ax[0].legend(fontsize=7)
for a in ax:
    a.grid(alpha=0.3, which="both")
fig.tight_layout()
fig.savefig(os.path.join(here, "heat_work_precision.png"), dpi=120)
print("wrote", os.path.join(here, "heat_work_precision.png"))
