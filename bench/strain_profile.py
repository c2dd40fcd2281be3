#!/usr/bin/python3
"""Effective plastic strain along the impact's centre line, from a run's last VTK
snapshot, against the CalculiX profiles of bench/fe_reference (issue 8).

The peak plastic strain sits in the first particle row at the face centre, where the
FE model's own value depends on its wall model (bar_wall: 0.30-0.37). Behind the
face the FE profile is pinned by both wall models and every mesh level (bar_wall from
0.75 mm on within 0.012, two_bars within 0.003 everywhere): a measure of the strain
field that one particle cannot move and that an independent method fixes.

SPH value at a point x on the line y = 0: the Shepard interpolation over the body's
particles,  eps(x) = sum_j V_j eps_j W(|x - x_j|, h_j) / sum_j V_j W(|x - x_j|, h_j),
V_j = 1/rho_j (equal masses: the bodies are uniform lattices of one material), W the
2D cubic spline (support 2h) whatever kernel the run used: a measuring operator, the
same for every variant. Distances are from the wall plane x = 0 (bar_wall; the FE
face-centre node is 0.041 mm off it with contact, on it with the held face) or from
the interface x = 0 into the left bar (two_bars, symmetric).

  /usr/bin/python3 bench/strain_profile.py RUN_DIR CASE      prints the profile and its errors
"""
import glob
import json
import math
import os
import sys

import numpy as np

FE_DIR = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fe_reference")
# The distances [mm from the face] compared: where both FE wall models agree (the
# face-centre value itself depends on the wall model; bench/fe_reference/README.md).
DISTANCES = {"bar_wall": (0.75, 1.0, 1.5, 2.0), "two_bars": (0.5, 1.0, 2.0, 3.0, 5.0)}
# which body the line runs through, and the direction from the face into it
LINE = {"bar_wall": (0, +1.0), "two_bars": (0, -1.0)}


def fe_profiles(case):
    """distance -> (contact, held face): the FE nodal PEEQ on the centre line of each wall
    model's finest mesh-study run in fe_reference/CASE_ccx.jsonl."""
    finest = {}
    for line in open(os.path.join(FE_DIR, case + "_ccx.jsonl")):
        r = json.loads(line)
        if r.get("label", "").startswith("mesh study") and r.get("peeq_profile_centre_nodes"):
            if r["wall_model"] not in finest or r["level"] > finest[r["wall_model"]]["level"]:
                finest[r["wall_model"]] = r
    out = {}
    for d in DISTANCES[case]:
        pair = []
        for model in ("contact", "bc"):
            r = finest[model]
            pair.append(r["peeq_profile_centre_nodes"][r["profile_x_mm"].index(d)])
        out[d] = tuple(pair)
    return out


def reference(case):
    """distance -> (reference value = mean of the wall models, half their spread)."""
    return {d: (0.5 * (a + b), 0.5 * abs(a - b)) for d, (a, b) in fe_profiles(case).items()}


def cubic_spline_2d(q):
    """Monaghan's M4 without its normalisation (it cancels in a Shepard sum), support q < 2."""
    return np.where(q < 1.0, 1.0 - 1.5 * q * q + 0.75 * q ** 3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))


def last_snapshot(run_dir):
    files = sorted(glob.glob(os.path.join(run_dir, "particles_[0-9][0-9][0-9][0-9][0-9].vtu")))
    if not files:
        raise SystemExit("%s: no particles_NNNNN.vtu (run with output.vtk = true)" % run_dir)
    return files[-1]


def profile(run_dir, case):
    """distance [mm] -> SPH value, for the distances of the FE table."""
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(last_snapshot(run_dir))
    reader.Update()
    grid = reader.GetOutput()
    pd = grid.GetPointData()
    x = vtk_to_numpy(grid.GetPoints().GetData())
    eps = vtk_to_numpy(pd.GetArray("effective_plastic_strain"))
    h = vtk_to_numpy(pd.GetArray("smoothing_length"))
    rho = vtk_to_numpy(pd.GetArray("density"))
    body = vtk_to_numpy(pd.GetArray("body_id"))
    which, direction = LINE[case]
    mine = body == which
    x, eps, h, rho = x[mine], eps[mine], h[mine], rho[mine]
    out = {}
    for d in DISTANCES[case]:
        r = np.hypot(x[:, 0] - direction * d * 1e-3, x[:, 1])
        w = cubic_spline_2d(r / h) / (rho * h * h)
        out[d] = float(np.sum(w * eps) / np.sum(w)) if np.sum(w) > 0.0 else float("nan")
    return out


def errors_of(values, case):
    """SPH values (distance -> value; keys as numbers or strings) -> {"profile_rms_error",
    "profile_max_error"}, relative to the FE mean over the compared distances."""
    ref = reference(case)
    by = {float(k): v for k, v in values.items()}
    errors = [(by[d] - ref[d][0]) / ref[d][0] for d in sorted(ref)]
    return {"profile_rms_error": math.sqrt(sum(e * e for e in errors) / len(errors)),
            "profile_max_error": max(errors, key=abs)}


def profile_errors(run_dir, case):
    """{"profile_mm": {d: value}, "profile_rms_error", "profile_max_error"} of a run."""
    values = profile(run_dir, case)
    out = {"profile_mm": {"%g" % d: values[d] for d in sorted(values)}}
    out.update(errors_of(values, case))
    return out


def main():
    if len(sys.argv) != 3 or sys.argv[2] not in DISTANCES:
        raise SystemExit(__doc__)
    run_dir, case = sys.argv[1], sys.argv[2]
    ref = reference(case)
    values = profile(run_dir, case)
    print("distance [mm]  SPH     FE (mean +- half spread)  error")
    for d in sorted(ref):
        print("%8.2f      %.4f  %.4f +- %.4f          %+.1f%%" % (d, values[d], ref[d][0], ref[d][1],
                                                                 100.0 * (values[d] - ref[d][0]) / ref[d][0]))
    e = errors_of(values, case)
    print("rms %.1f%%, largest %+.1f%%" % (100.0 * e["profile_rms_error"], 100.0 * e["profile_max_error"]))


if __name__ == "__main__":
    main()
