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
import math
import os
import sys

# FE nodal PEEQ on the centre line (bench/fe_reference/README.md), the finest level of
# each wall model: distance [mm] -> (contact, held face).
FE_PROFILE = {
    "bar_wall": {0.75: (0.246, 0.240), 1.0: (0.211, 0.214), 1.5: (0.150, 0.162), 2.0: (0.115, 0.123)},
    "two_bars": {0.5: (0.285, 0.282), 1.0: (0.265, 0.263), 2.0: (0.208, 0.207), 3.0: (0.147, 0.147),
                 5.0: (0.054, 0.054)},
}
# which body the line runs through, and the direction from the face into it
LINE = {"bar_wall": (0, +1.0), "two_bars": (0, -1.0)}


def reference(case):
    """distance -> (reference value = mean of the wall models, half their spread)."""
    return {d: (0.5 * (a + b), 0.5 * abs(a - b)) for d, (a, b) in FE_PROFILE[case].items()}


def cubic_spline_2d(q):
    """Monaghan's M4 without its normalisation (it cancels in a Shepard sum), support q < 2."""
    if q < 1.0:
        return 1.0 - 1.5 * q * q + 0.75 * q ** 3
    if q < 2.0:
        return 0.25 * (2.0 - q) ** 3
    return 0.0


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
    out = {}
    for d in sorted(FE_PROFILE[case]):
        px, num, den = direction * d * 1e-3, 0.0, 0.0
        for j in range(len(eps)):
            if body[j] != which:
                continue
            r = math.hypot(x[j][0] - px, x[j][1])
            if r >= 2.0 * h[j]:
                continue
            w = cubic_spline_2d(r / h[j]) / (rho[j] * h[j] * h[j])
            num += w * eps[j]
            den += w
        out[d] = num / den if den > 0.0 else float("nan")
    return out


def profile_errors(run_dir, case):
    """{"profile_mm": {d: value}, "profile_rms_error": relative RMS error against the FE
    mean over the table's distances, "profile_max_error": the largest relative error}."""
    ref = reference(case)
    values = profile(run_dir, case)
    errors = [(values[d] - ref[d][0]) / ref[d][0] for d in sorted(ref)]
    return {"profile_mm": {"%g" % d: values[d] for d in sorted(values)},
            "profile_rms_error": math.sqrt(sum(e * e for e in errors) / len(errors)),
            "profile_max_error": max(errors, key=abs)}


def main():
    if len(sys.argv) != 3 or sys.argv[2] not in FE_PROFILE:
        raise SystemExit(__doc__)
    run_dir, case = sys.argv[1], sys.argv[2]
    ref = reference(case)
    values = profile(run_dir, case)
    print("distance [mm]  SPH     FE (mean +- half spread)  error")
    for d in sorted(ref):
        print("%8.2f      %.4f  %.4f +- %.4f          %+.1f%%" % (d, values[d], ref[d][0], ref[d][1],
                                                                 100.0 * (values[d] - ref[d][0]) / ref[d][0]))
    e = profile_errors(run_dir, case)
    print("rms %.1f%%, largest %+.1f%%" % (100.0 * e["profile_rms_error"], 100.0 * e["profile_max_error"]))


if __name__ == "__main__":
    main()
