#!/usr/bin/python3
"""Plot a thermosph run: contact-face node histories, the energy balance and, for
thermo-mechanical runs, temperatures.

usage: /usr/bin/python3 scripts/plot_run.py RUN_DIR
    -> RUN_DIR/history.png, RUN_DIR/energy.png (and RUN_DIR/temperature.png)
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
for k in ["kinetic", "internal", "plastic_dissipation", "viscous_dissipation", "wall_work", "total", "thermal",
          "cold_work", "surface_heat"]:
    if k in e:
        ax[0].plot(t, e[k], label=k)
ax[0].set(xlabel="t (us)", ylabel="energy (J per m depth)", title="energy balance")
ax[0].legend()
ax[1].plot(t, [d * 100 for d in e["relative_drift"]])
ax[1].set(xlabel="t (us)", ylabel="relative drift (%)", title="(total - total_0) / total_0")
for a in ax:
    a.grid(alpha=0.3)
fig.tight_layout()
fig.savefig(run + "/energy.png", dpi=120)
written = [run + "/history.png", run + "/energy.png"]

# Temperatures (thermo-mechanical runs): each probe and the hottest particle. A run
# with a cooling phase spans microseconds to seconds: a log time axis then.
temps = [k for k in h if k.endswith("_temperature") and k != "max_temperature"]
temps += ["max_temperature"] if "max_temperature" in h else []
if temps:
    t_s = h["time"]
    fig, ax = plt.subplots(figsize=(6, 4))
    logscale = t_s[-1] > 1e3 * min([x for x in t_s if x > 0] or [1.0])
    for k in temps:
        pts = [(x, y) for x, y in zip(t_s, h[k]) if not logscale or x > 0]
        ax.plot([x for x, _ in pts], [y for _, y in pts], label=k.replace("_temperature", "") if k != "max_temperature" else "hottest particle")
    if logscale:
        ax.set_xscale("log")
    ax.set(xlabel="t (s)", ylabel="temperature (K)", title="temperatures")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(run + "/temperature.png", dpi=120)
    written.append(run + "/temperature.png")
print("wrote", *written)
