#!/usr/bin/python3
"""Plot a thermosph run: contact-face node histories and the energy balance.

usage: /usr/bin/python3 scripts/plot_run.py RUN_DIR   -> RUN_DIR/history.png, RUN_DIR/energy.png
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


run = sys.argv[1]
h = read(run + "/history.csv")
t = [x * 1e6 for x in h["time"]]
probes = sorted({k[: -len("_ux")] for k in h if k.endswith("_ux")})
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for p in probes:
    ax[0].plot(t, [u * 1e3 for u in h[p + "_ux"]], label=p + " u_x")
    ax[0].plot(t, [u * 1e3 for u in h[p + "_uy"]], "--", label=p + " u_y")
    ax[1].plot(t, h[p + "_eps_p"], label=p)
ax[0].set(xlabel="t (us)", ylabel="displacement (mm)", title="contact-face nodes (plane strain)")
ax[1].set(xlabel="t (us)", ylabel="effective plastic strain", title="contact-face nodes")
for a in ax:
    a.legend()
    a.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(run + "/history.png", dpi=120)

e = read(run + "/energy.csv")
t = [x * 1e6 for x in e["time"]]
fig, ax = plt.subplots(1, 2, figsize=(11, 4))
for k in ["kinetic", "internal", "plastic_dissipation", "viscous_dissipation", "wall_work", "total"]:
    ax[0].plot(t, e[k], label=k)
ax[0].set(xlabel="t (us)", ylabel="energy (J per m depth)", title="energy balance")
ax[0].legend()
ax[1].plot(t, [d * 100 for d in e["relative_drift"]])
ax[1].set(xlabel="t (us)", ylabel="relative drift (%)", title="(total - total_0) / total_0")
for a in ax:
    a.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(run + "/energy.png", dpi=120)
print("wrote", run + "/history.png", run + "/energy.png")
