#!/usr/bin/python3
"""The material lines of a 3D revolved bar's quarter in its last snapshot.

Plots, in (radius, height), the particles of the lattice layer next to the plane z = 0
in the reference configuration (x0_z < LAYER), wherever they went, coloured by the
effective plastic strain: in the total-Lagrangian scheme the lattice columns stay
material lines, so a zig-zag (an hourglass mode) or a parting would show.

  /usr/bin/python3 bench/material_lines.py RUN_DIR OUT.png [LAYER_m] [HEIGHT_mm]
"""
import glob
import sys

import matplotlib
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    run, out = sys.argv[1], sys.argv[2]
    layer = float(sys.argv[3]) if len(sys.argv) > 3 else 0.25e-3
    height = float(sys.argv[4]) if len(sys.argv) > 4 else 12.0
    last = sorted(glob.glob(run + "/particles_*.vtu"))[-1]
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(last)
    reader.Update()
    grid = reader.GetOutput()
    x = vtk_to_numpy(grid.GetPoints().GetData())
    data = grid.GetPointData()
    x0 = x - vtk_to_numpy(data.GetArray("displacement"))
    eps = vtk_to_numpy(data.GetArray("effective_plastic_strain"))
    sel = x0[:, 2] < layer
    radius = np.hypot(x[sel, 0], x[sel, 2]) * 1e3
    fig, ax = plt.subplots(figsize=(6, 8))
    dots = ax.scatter(radius, x[sel, 1] * 1e3, c=eps[sel], s=8, cmap="jet")
    ax.set_aspect("equal")
    ax.set_ylim(-0.5, height)
    ax.set_xlabel("radius, mm")
    ax.set_ylabel("height above the anvil, mm")
    ax.set_title(last.split("/")[-1])
    fig.colorbar(dots, label="effective plastic strain")
    fig.savefig(out, dpi=80)


if __name__ == "__main__":
    main()
