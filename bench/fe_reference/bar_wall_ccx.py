#!/usr/bin/python3
"""Aluminium bar on a frictionless rigid wall, plane strain: finite-element
reference computed with CalculiX (ccx 2.20), for two seed cases (--case):

  bar_wall (default, cases/bar_wall.toml): bar L = 25 mm (x) by W = 7.5 mm (y), every
     point at -50 m/s into the wall x = 0, followed to 35 us.  rho = 2700,
     E = 68.9 GPa, nu = 0.33, yield 117 MPa, uniaxial tangent modulus E_T = 6.8 MPa.
  two_bars (cases/two_bars.toml): two identical bars 30 mm x 10 mm, each at 100 m/s
     towards the other, touching at x = 0 at t = 0, unilateral contact, followed to
     20 us.  By mirror symmetry about x = 0 the interface is a frictionless rigid
     wall that the bar can leave (sigma_xy is odd under the mirror, both faces slide
     alike), so the model is the right bar, 0 <= x <= 30 mm, at -100 m/s on the wall
     x = 0.  rho = 2700, E = 73 GPa, nu = 0.33, yield 290 MPa, E_T = 388 MPa.

Both: von Mises, linear isotropic hardening with plastic modulus
H = E E_T / (E - E_T), NLGEOM, rate independent, isothermal, SI units.

Writes a ccx input deck for a given mesh level, runs ccx, parses the .dat output
and the ccx log and prints (optionally appends to a .jsonl file) one JSON line with
the final length, impact-face width, peak equivalent plastic strain (and where it
is), the PEEQ profile along the centre line, the energies (two_bars also the mean
x-velocity of the bar), the number of increments and the wall time.

Model: half of the bar (symmetry plane y = 0, u_y = 0 there), 0 <= x <= L,
0 <= y <= W/2, meshed with nx x ny elements, nx = NX1 k, ny = floor(NY1 k + 1/2) at
level k (CASES below).  bar_wall: 60 k x 10 k, hy = 0.375 / k mm,
hx = 0.41667 / k mm, level 2 is the SPH seed lattice (dx = 25/120 mm,
dy = 7.5/40 mm).  two_bars: NX1 x NY1 = 45 x 7.5, i.e. 45 x 8, 90 x 15, 180 x 30 at
levels 1, 2, 4; level 2 is the SPH seed lattice (dx = dy = 1/3 mm).  Plane strain as a one-element-thick slab of
C3D8R bricks (thickness --thickness-rel x hy in z) with u_z = 0 on every node.
C3D8R carries ccx's built-in hourglass control (automatic since ccx 2.3).  Nodes
of the z = 0 face carry the 2D node numbers j * (nx + 1) + i + 1; the z = t face
adds an offset.  Energies are per metre depth of the full bar: ccx's values x 2 / t.

The wall (--wall):
  contact (default): frictionless node-to-surface penalty contact of the impact-face
     nodes with a fixed plate (C3D8, all DOF fixed, one master face by default,
     --plate-faces) occupying -1 mm <= x <= 0; every node of the bar starts at
     -v.  Lift-off possible.  Linear penalty, slope
     --contact-slope (default E / hx: it keeps ccx's stable increment at the
     Courant value and the energy balanced; 10 E / hx makes ccx cut the increment
     3x and gains ~1.4 % energy in bar_wall, see README.md).
  bc (as taylor_copper_ccx.py): the impact-face nodes (x = 0) get u_x = 0 for the
     whole run and are free in y (frictionless); they start at rest, every other
     node at -v.  No lift-off is possible: the reactions are printed so that
     tensile reactions (where a real contact would open) show.

Time integration: explicit *DYNAMIC (central differences, lumped mass), ccx's own
stable time increment, fixed for the run (a 0.1 us probe run tells it, from
which the print frequency for about --n-out outputs follows).

Examples:
  bar_wall_ccx.py --level 2 --jsonl bar_wall_ccx.jsonl
  bar_wall_ccx.py --case two_bars --level 2 --jsonl two_bars_ccx.jsonl
  bar_wall_ccx.py --summarize bar_wall_ccx.jsonl
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import time

import numpy as np

import ccx_common
from ccx_common import parse_dat, richardson, write_id_lines

# ---------------------------------------------------------------- problem data
CASES = {
    "bar_wall": dict(           # cases/bar_wall.toml
        title="Al bar on a rigid wall (bar_wall)",
        length=25.0e-3,         # m, along x (impact axis)
        half_w=3.75e-3,         # m, half height (symmetry plane y = 0)
        velocity=50.0,          # m/s, towards the wall (-x)
        t_end=35e-6,            # s
        rho=2700.0, young=68.9e9, poisson=0.33,
        yield_stress=117e6,     # Pa
        e_tangent=6.8e6,        # Pa, uniaxial tangent modulus (H = 6.8007 MPa)
        nx1=60, ny1=10,         # elements of level 1 (half model)
        n_out=14,
        profile_x_mm=[0.0, 0.05, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.25, 1.5, 2.0],
        print_velocity=False,   # the bar_wall decks stay as they were run
        richardson=("final_length_mm", "centre_line_length_mm", "face_width_mm",
                    "body_width_mm", "peeq_max", "peeq_centre_node")),
    "two_bars": dict(           # cases/two_bars.toml, the right bar on the mirror plane
        title="Al bar on the mirror plane of two colliding bars (two_bars)",
        length=30.0e-3, half_w=5.0e-3, velocity=100.0, t_end=20e-6,
        rho=2700.0, young=73.0e9, poisson=0.33,
        yield_stress=290e6, e_tangent=388e6,    # H = 390.07 MPa
        # level 1 45 x 8 (hx 0.667, hy 0.625 mm); levels 2, 4: 90 x 15, 180 x 30,
        # i.e. dx = dy = 1/3 mm (the SPH seed lattice) and 1/6 mm
        nx1=45, ny1=7.5,
        n_out=20,
        profile_x_mm=[0.0, 0.1, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0],
        print_velocity=True,    # nodal V: the bar's momentum (mean x-velocity)
        richardson=("final_length_mm", "centre_line_length_mm", "face_width_mm",
                    "peeq_max", "peeq_centre_node", "peeq_corner_node",
                    "mean_vx_final_m_per_s", "plastic_work_at_t_last_J_per_m")),
}


class Case:
    """The selected problem: CASES[name] as attributes."""

    def __init__(self, name):
        self.name = name
        self.__dict__.update(CASES[name])
        self.h_plastic = self.young * self.e_tangent / (self.young - self.e_tangent)

    def mesh_size(self, level):
        return self.nx1 * level, int(math.floor(self.ny1 * level + 0.5))


C = Case("bar_wall")            # replaced in main() by --case


# ---------------------------------------------------------------- mesh
class Mesh:
    """Structured nx x ny mesh of the half bar; node id = j * (nx + 1) + i + 1 on
    the z = 0 face (i along x, j along y), + off on the z = t face."""

    def __init__(self, nx, ny, thickness):
        self.nx, self.ny, self.t = nx, ny, thickness
        self.ni, self.nj = nx + 1, ny + 1
        self.hx, self.hy = C.length / nx, C.half_w / ny
        self.nodes = {}
        for j in range(self.nj):
            for i in range(self.ni):
                self.nodes[self.nid(i, j)] = (self.hx * i, self.hy * j)
        self.off = 10 ** len(str(max(self.nodes)))
        self.elements = []          # (eid, [4 front node ids, ccw], (i, j))
        eid = 0
        for j in range(ny):
            for i in range(nx):
                eid += 1
                self.elements.append((eid, [self.nid(i, j), self.nid(i + 1, j),
                                            self.nid(i + 1, j + 1), self.nid(i, j + 1)], (i, j)))

    def nid(self, i, j):
        return j * self.ni + i + 1

    def face_nodes(self):           # x = 0, from the axis outwards
        return [self.nid(0, j) for j in range(self.nj)]

    def sym_nodes(self):            # y = 0 (centre line), from the face on
        return [self.nid(i, 0) for i in range(self.ni)]

    def eid(self, i, j):
        return j * self.nx + i + 1




# ---------------------------------------------------------------- deck
def write_material(f, args):
    ccx_common.write_material(f, "AL", C.young, C.poisson, C.yield_stress, C.h_plastic, C.rho,
                              args.elastic)


def write_wall_plate(f, mesh, args):
    """Fixed plate (the rigid wall) at -1 mm <= x <= 0, -hy/2 <= y <= 3 W/2, same
    thickness, --plate-faces elements along y (0: 3 ny); its face x = 0 is the
    master surface, the bar's impact-face nodes (front and back) the slave nodes
    (frictionless, linear penalty).  The plate is flat and fixed, so one face is
    enough, and ccx's contact cost grows with the number of master faces."""
    n_y = args.plate_faces or 3 * mesh.ny
    y_hi, thick = 3.0 * C.half_w, 1e-3
    base = 4 * mesh.off
    ids = {}
    f.write("*NODE, NSET=NWALL\n")
    k = 0
    for a, x in enumerate((-thick, 0.0)):
        for j in range(n_y + 1):
            for side, z in enumerate((0.0, mesh.t)):
                k += 1
                ids[(a, j, side)] = base + k
                f.write("%d, %.12e, %.12e, %.12e\n" % (base + k, x, y_hi * j / n_y - 0.5 * mesh.hy, z))
    f.write("*ELEMENT, TYPE=C3D8, ELSET=EWALL\n")
    elems = []
    for j in range(n_y):
        q = [(0, j), (1, j), (1, j + 1), (0, j + 1)]
        conn = [ids[(a, b, 0)] for a, b in q] + [ids[(a, b, 1)] for a, b in q]
        elems.append(base + j + 1)
        f.write("%d, %s\n" % (base + j + 1, ", ".join(str(c) for c in conn)))
    f.write("*SOLID SECTION, ELSET=EWALL, MATERIAL=AL\n\n")
    f.write("*SURFACE, NAME=SWALL, TYPE=ELEMENT\n")
    for e in elems:
        f.write("%d, S4\n" % e)          # face 2-6-7-3: x = 0, normal +x
    f.write("*SURFACE, NAME=SBAR, TYPE=NODE\nNFACE\n")
    f.write("*CONTACT PAIR, INTERACTION=SI1, TYPE=NODE TO SURFACE\nSBAR, SWALL\n")
    f.write("*SURFACE INTERACTION, NAME=SI1\n")
    f.write("*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR\n%.6e, %.6e\n"
            % (args.contact_slope, args.contact_tension))


def write_deck(path, mesh, args):
    off = mesh.off
    front = sorted(mesh.nodes)
    face = mesh.face_nodes()
    sym = mesh.sym_nodes()
    with open(path, "w") as f:
        f.write("*HEADING\n%s, plane strain C3D8R slab, %d x %d, SI\n"
                % (C.title, mesh.nx, mesh.ny))
        f.write("*NODE, NSET=NALL\n")
        for n in front:
            x, y = mesh.nodes[n]
            f.write("%d, %.12e, %.12e, 0.0\n" % (n, x, y))
            f.write("%d, %.12e, %.12e, %.12e\n" % (n + off, x, y, mesh.t))
        f.write("*ELEMENT, TYPE=%s, ELSET=EALL\n" % args.element)
        for eid, conn, _ in mesh.elements:
            f.write("%d, %s\n" % (eid, ", ".join(str(c) for c in conn + [c + off for c in conn])))
        f.write("*NSET, NSET=NFRONT\n")
        write_id_lines(f, front)
        f.write("*NSET, NSET=NFACE\n")
        write_id_lines(f, face + [n + off for n in face])
        f.write("*NSET, NSET=NSYM\n")
        write_id_lines(f, sym + [n + off for n in sym])
        fset = set(face) if args.wall == "bc" else set()
        f.write("*NSET, NSET=NVEL\n")
        write_id_lines(f, [n for n in front if n not in fset] + [n + off for n in front if n not in fset])
        write_material(f, args)
        f.write("*SOLID SECTION, ELSET=EALL, MATERIAL=AL\n\n")
        if args.wall == "contact":
            write_wall_plate(f, mesh, args)
        # plane strain: u_z = 0 everywhere; symmetry plane y = 0: u_y = 0
        f.write("*BOUNDARY\nNALL, 3, 3, 0.0\nNSYM, 2, 2, 0.0\n")
        if args.wall == "bc":
            f.write("NFACE, 1, 1, 0.0\n")
        else:
            f.write("NWALL, 1, 3, 0.0\n")
        # node-type surface on the velocity set: the work-around for ccx 2.20 not
        # copying initial velocities onto expanded nodes (Dhondtguido/CalculiX #63),
        # kept as in the Taylor script; harmless for 3D elements
        f.write("*SURFACE, NAME=SVEL, TYPE=NODE\nNVEL\n")
        f.write("*INITIAL CONDITIONS, TYPE=VELOCITY\nNVEL, 1, %.6f\n" % (-args.velocity))
        # ccx prints every increment of an explicit step whatever TIME POINTS say:
        # print every out_freq-th increment instead (the last always)
        sel = "FREQUENCY=%d" % args.out_freq
        f.write("*STEP, NLGEOM, INC=%d\n" % args.max_inc)
        f.write("*DYNAMIC, EXPLICIT\n%.6e, %.6e\n" % (args.dt, args.t_end))
        f.write("*NODE PRINT, NSET=NFRONT, %s\n%s\n" % (sel, "U, V" if C.print_velocity else "U"))
        f.write("*NODE PRINT, NSET=%s, %s\nRF\n" % ("NWALL" if args.wall == "contact" else "NFACE", sel))
        f.write("*EL PRINT, ELSET=EALL, %s\nPEEQ\n" % sel)
        f.write("*EL PRINT, ELSET=EALL, %s, TOTALS=ONLY\nELSE, EVOL\n" % sel)
        # stresses and element volumes (elastic energy -> plastic work).  ccx keeps
        # one print frequency per step (the last FREQUENCY given wins), so these
        # come at every output too
        f.write("*EL PRINT, ELSET=EALL, %s\nS, EVOL\n" % sel)
        f.write("*END STEP\n")


# ---------------------------------------------------------------- .dat parsing




def elastic_energy(stress_rows, vol_rows, scale):
    """Elastic (recoverable) energy, per metre depth of the full bar, from the
    Cauchy stresses and current volumes: 0.5 sigma : C^-1 : sigma dV (small elastic
    strains; the Kirchhoff/Cauchy difference J - 1 is ~1e-3 here)."""
    vol = {int(r[0]): r[1] for r in vol_rows}
    g = C.young / (2.0 * (1.0 + C.poisson))
    k = C.young / (3.0 * (1.0 - 2.0 * C.poisson))
    w = 0.0
    for r in stress_rows:
        e = int(r[0])
        sxx, syy, szz, sxy, sxz, syz = r[2:8]
        p = (sxx + syy + szz) / 3.0
        dev2 = ((sxx - p) ** 2 + (syy - p) ** 2 + (szz - p) ** 2
                + 2.0 * (sxy ** 2 + sxz ** 2 + syz ** 2))
        w += (0.5 * p * p / k + 0.25 * dev2 / g) * vol.get(e, 0.0)
    return w * scale


def interp_profile(xs, vs, targets):
    xs, vs = np.asarray(xs), np.asarray(vs)
    order = np.argsort(xs)
    xs, vs = xs[order], vs[order]
    out = []
    for t in targets:
        out.append(None if t < xs[0] - 1e-12 or t > xs[-1] else round(float(np.interp(t, xs, vs)), 5))
    return out


def analyse(blocks, mesh, args, scale):
    out = {}
    ublks = [b for b in blocks if b[0].startswith("displacements")]
    if not ublks:
        return out
    face = mesh.face_nodes()
    sym = mesh.sym_nodes()
    shape = []
    for b in ublks:
        xs, ys, fy = [], [], []
        u = {int(r[0]): r for r in b[3]}
        for n, (x0, y0) in mesh.nodes.items():
            if n in u:
                xs.append(x0 + u[n][1])
                ys.append(y0 + u[n][2])
        fy = [mesh.nodes[n][1] + u[n][2] for n in face if n in u]
        if xs and fy:
            shape.append({"t_us": round(b[2] * 1e6, 4),
                          "length_mm": round((max(xs) - min(xs)) * 1e3, 5),
                          "face_width_mm": round(2e3 * max(fy), 5)})
    out["shape_history"] = shape
    vblks_ = [b for b in blocks if b[0].startswith("velocit")]
    if vblks_:
        # the bar's momentum with ccx's lumped mass: on this uniform mesh every
        # element gives each of its nodes the same share, so a node weighs as many
        # elements as touch it.  Mean x-velocity = momentum / mass (+x: away from
        # the wall); the kinetic energy from the same weights checks them
        wt = {}
        for _, cn, _ in mesh.elements:
            for n in cn:
                wt[n] = wt.get(n, 0) + 1
        m_node = C.rho * C.length * 2.0 * C.half_w / (4.0 * len(mesh.elements))  # per m depth, full bar
        vh = []
        for b in vblks_:
            v = {int(r[0]): r for r in b[3] if int(r[0]) in wt}
            if len(v) != len(wt):
                continue
            wsum = sum(wt.values())
            vh.append({"t_us": round(b[2] * 1e6, 4),
                       "mean_vx_m_per_s": sum(wt[n] * v[n][1] for n in wt) / wsum,
                       "ke_from_v_J_per_m": 0.5 * m_node * sum(
                           wt[n] * (v[n][1] ** 2 + v[n][2] ** 2) for n in wt),
                       "face_centre_vx_m_per_s": v[face[0]][1],
                       "face_corner_vx_m_per_s": v[face[-1]][1]})
        out["velocity_history"] = vh
        if vh and abs(vh[-1]["t_us"] - ublks[-1][2] * 1e6) < 1e-6:
            out["mean_vx_final_m_per_s"] = vh[-1]["mean_vx_m_per_s"]
            out["ke_from_v_final_J_per_m"] = vh[-1]["ke_from_v_J_per_m"]
    ub = ublks[-1]
    t_last = ub[2]
    out["t_last_us"] = round(t_last * 1e6, 6)
    coords = {}
    for row in ub[3]:
        n = int(row[0])
        if n in mesh.nodes:
            x0, y0 = mesh.nodes[n]
            coords[n] = (x0 + row[1], y0 + row[2])
    xs = np.array([c[0] for c in coords.values()])
    ys = np.array([c[1] for c in coords.values()])
    # length: overall x extent of the body (SPH: extent of the particle centres along
    # the impact axis plus one spacing, i.e. the material extent); also along y = 0
    out["final_length_mm"] = float(xs.max() - xs.min()) * 1e3
    out["centre_line_length_mm"] = (coords[sym[-1]][0] - coords[sym[0]][0]) * 1e3
    out["x_min_um"] = float(xs.min()) * 1e6          # below 0: into the wall (contact)
    out["face_width_mm"] = 2.0 * max(coords[n][1] for n in face) * 1e3
    out["body_width_mm"] = 2.0 * float(ys.max()) * 1e3
    out["body_width_at_x_mm"] = coords[max(coords, key=lambda n: coords[n][1])][0] * 1e3
    corner, centre = face[-1], face[0]
    out["corner_node_mm"] = [round(c * 1e3, 5) for c in coords[corner]]
    out["corner_uy_mm"] = (coords[corner][1] - C.half_w) * 1e3
    out["centre_node_mm"] = [round(c * 1e3, 5) for c in coords[centre]]
    far = mesh.nid(mesh.nx, 0)
    out["rear_centre_ux_mm"] = (coords[far][0] - C.length) * 1e3
    # the deformed outline (mm): impact face upwards, then the top edge y = W/2
    outline = face + [mesh.nid(i, mesh.ny) for i in range(1, mesh.ni)]
    out["_outline"] = [(round(coords[n][0] * 1e3, 5), round(coords[n][1] * 1e3, 5)) for n in outline]
    pbs = [b for b in blocks if b[0].startswith("equivalent plastic strain")]
    if pbs:
        rows = pbs[-1][3]
        pe = {int(r[0]): r[2] for r in rows}
        best = max(pe, key=pe.get)
        conn = mesh.elements[best - 1][1]
        out["peeq_max"] = pe[best]
        out["peeq_max_elem_ij"] = list(mesh.elements[best - 1][2])
        out["peeq_max_at_x_mm"] = float(np.mean([coords[n][0] for n in conn])) * 1e3
        out["peeq_max_at_y_mm"] = float(np.mean([coords[n][1] for n in conn])) * 1e3
        # nodal PEEQ: mean of the adjacent elements (C3D8R has one integration
        # point, ccx's own extrapolation to the nodes is this same average)
        acc = {}
        for eid, cn, _ in mesh.elements:
            for n in cn:
                acc.setdefault(n, []).append(pe[eid])
        pn = {n: float(np.mean(v)) for n, v in acc.items()}
        bn = max(pn, key=pn.get)
        out["peeq_node_max"] = pn[bn]
        out["peeq_node_max_at_mm"] = [round(c * 1e3, 5) for c in coords[bn]]
        out["peeq_centre_node"] = pn[centre]
        out["peeq_corner_node"] = pn[corner]
        out["peeq_centre_element"] = pe[mesh.eid(0, 0)]
        out["peeq_corner_element"] = pe[mesh.eid(0, mesh.ny - 1)]
        # centre-line profile: nodal values on y = 0 and the first element row,
        # interpolated at fixed deformed distances from the impact face (from the
        # face-centre node: after lift-off the face is no longer at x = 0)
        x_face = coords[centre][0] * 1e3
        nx_ = [coords[n][0] * 1e3 - x_face for n in sym]
        nv_ = [pn[n] for n in sym]
        out["profile_x_mm"] = C.profile_x_mm
        out["peeq_profile_centre_nodes"] = interp_profile(nx_, nv_, C.profile_x_mm)
        ex_, ev_ = [], []
        for i in range(mesh.nx):
            cn = mesh.elements[mesh.eid(i, 0) - 1][1]
            ex_.append(float(np.mean([coords[n][0] for n in cn])) * 1e3 - x_face)
            ev_.append(pe[mesh.eid(i, 0)])
        out["peeq_profile_first_row_elements"] = interp_profile(ex_, ev_, C.profile_x_mm)
        out["first_row_centroid_y_mm"] = float(np.mean(
            [coords[n][1] for n in mesh.elements[0][1]])) * 1e3
        out["peeq_centre_nodes_raw"] = [[round(a, 4), round(b, 5)] for a, b in zip(nx_, nv_)
                                        if a <= C.profile_x_mm[-1] + 0.5]
        # the face: nodal PEEQ from the centre outwards
        out["peeq_face_nodes_raw"] = [[round(coords[n][1] * 1e3, 4), round(pn[n], 5)] for n in face]
        out["plastic_area_fraction"] = sum(1 for v in pe.values() if v > 0) / len(pe)
    out["ke_initial_J_per_m"] = 0.5 * C.rho * C.length * 2 * C.half_w * args.velocity ** 2
    sblks = [b for b in blocks if b[0].startswith("stresses")]
    vblks = [b for b in blocks if b[0].startswith("volume") and len(b[3]) > 1]
    if sblks and vblks and abs(sblks[-1][2] - t_last) < 1e-12:
        out["elastic_energy_final_J_per_m"] = elastic_energy(sblks[-1][3], vblks[-1][3], scale)
    # internal energy at the last output (the .dat's ELSE total equals the log's
    # internal energy at the same time); the log's last entry can be up to one
    # print interval earlier, so W_p at t_last comes from this one
    ieb = [b for b in blocks if b[0].startswith("total internal energy") and b[3]]
    if ieb and abs(ieb[-1][2] - t_last) < 1e-12:
        out["ie_at_t_last_J_per_m"] = ieb[-1][3][0][0] * scale
        if "elastic_energy_final_J_per_m" in out:
            out["plastic_work_at_t_last_J_per_m"] = (out["ie_at_t_last_J_per_m"]
                                                     - out["elastic_energy_final_J_per_m"])
    tv = [b for b in blocks if b[0].startswith("total volume") and b[3]]
    if tv:
        out["area_final_mm2_full"] = tv[-1][3][0][0] * scale * 1e6
    # wall reactions per 2D face node (front + back summed), per metre depth of the
    # full bar; positive = compressive (the wall pushes the bar in +x)
    rhist = []
    for b in blocks:
        if not b[0].startswith("forces") or not b[3]:
            continue
        fx = {}
        for r in b[3]:
            n = int(r[0])
            if args.wall == "contact":
                fx[0] = fx.get(0, 0.0) + scale * r[1]      # plate supports: +x when the bar pushes
                continue
            base = n if n in mesh.nodes else n - mesh.off
            fx[base] = fx.get(base, 0.0) + scale * r[1]
        rec = {"t_us": round(b[2] * 1e6, 4), "sum_fx_N_per_m": round(sum(fx.values()), 1)}
        if args.wall == "bc":
            ten = sorted(n for n, v in fx.items() if v < 0.0)
            rec["n_tensile"] = len(ten)
            rec["min_fx_N_per_m"] = round(min(fx.values()), 1)
            if ten:
                rec["tensile_y0_mm"] = [round(mesh.nodes[n][1] * 1e3, 4) for n in ten]
        rhist.append(rec)
    out["wall_reaction_history"] = rhist
    if args.wall == "contact":
        lift = []
        for b in ublks:
            u = {int(r[0]): r for r in b[3]}
            gaps = [(mesh.nodes[n][1], u[n][1]) for n in face if n in u]
            up = [(y, g) for y, g in gaps if g > 1e-6]
            lift.append({"t_us": round(b[2] * 1e6, 4), "n_lifted": len(up),
                         "lifted_y0_mm": [round(y * 1e3, 4) for y, _ in up],
                         "max_gap_um": round(max([g for _, g in up], default=0.0) * 1e6, 3),
                         "max_penetration_um": round(max(0.0, -min(g for _, g in gaps)) * 1e6, 3)})
        out["face_liftoff_history"] = lift
        out["liftoff_output_times_us"] = [h["t_us"] for h in lift if h["n_lifted"]]
        out["max_penetration_um"] = max(h["max_penetration_um"] for h in lift)
    else:
        out["tensile_reaction_output_times_us"] = [h["t_us"] for h in rhist if h.get("n_tensile")]
    return out


# ---------------------------------------------------------------- summary


def fmt(v, spec="%.4f"):
    return "-" if v is None else spec % v


def summarize_motion(lv, wall):
    """two_bars: the bar's mean x-velocity, energies against the initial KE, and
    when the face leaves the wall (contact) or pulls on it (bc)."""
    print("  lvl  mean_vx_m/s  t(vx=0)_us  F_wall_end_N/m  (mean_vx history at outputs)")
    for n in sorted(lv):
        r = lv[n]
        vh = r.get("velocity_history", [])
        tz = None           # the bar at rest: linear between the outputs around it
        for a, b in zip(vh, vh[1:]):
            va, vb = a["mean_vx_m_per_s"], b["mean_vx_m_per_s"]
            if va < 0.0 <= vb:
                tz = a["t_us"] + (b["t_us"] - a["t_us"]) * (-va) / (vb - va)
        rh = r.get("wall_reaction_history", [])
        print("  %-3d  %8.3f     %7s     %10s      %s"
              % (n, r.get("mean_vx_final_m_per_s", float("nan")), fmt(tz, "%.2f"),
                 fmt(rh[-1]["sum_fx_N_per_m"] if rh else None, "%.3g"),
                 " ".join("%.2f" % h["mean_vx_m_per_s"] for h in vh)))
    print("  energies at the last output (KE from V, IE from the .dat); KE_log, KE+IE: ccx log")
    print("  lvl  KE0_J/m  E0_J/m   KE_log   KE(V)_J/m  Wp_J/m (%KE0, %E0)  elastic_J/m  KE(V)+IE  KE+IE range_J/m")
    for n in sorted(lv):
        r = lv[n]
        ke0 = r["ke_initial_J_per_m"]
        tot = [h["ke_J_per_m"] + h["ie_J_per_m"] for h in r.get("energy_history", [])]
        wp = r.get("plastic_work_at_t_last_J_per_m")
        e0 = r.get("energy_start_of_step_J_per_m", ke0)
        print("  %-3d  %7.1f  %7.1f  %7.1f  %9.1f  %7.1f (%4.1f, %4.1f)  %11.1f  %8.1f  %.1f-%.1f"
              % (n, ke0, e0, r.get("ke_final_J_per_m", float("nan")),
                 r.get("ke_from_v_final_J_per_m", float("nan")), wp if wp is not None else float("nan"),
                 100.0 * wp / ke0 if wp is not None else float("nan"),
                 100.0 * wp / e0 if wp is not None else float("nan"),
                 r.get("elastic_energy_final_J_per_m", float("nan")),
                 r.get("ke_from_v_final_J_per_m", float("nan")) + r.get("ie_at_t_last_J_per_m", float("nan")),
                 min(tot or [0.0]), max(tot or [0.0])))
    for n in sorted(lv):
        r = lv[n]
        if wall == "contact":
            lh = r.get("face_liftoff_history", [])
            print("  lvl %d lift-off (t_us: face nodes off of %d, max gap um): %s; max penetration %.3f um"
                  % (n, r["ny"] + 1, ", ".join("%g: %d %.2f" % (h["t_us"], h["n_lifted"], h["max_gap_um"])
                                               for h in lh if h["n_lifted"]) or "none",
                     r.get("max_penetration_um", 0.0)))
        else:
            rh = r.get("wall_reaction_history", [])
            print("  lvl %d tensile wall reactions (t_us: nodes, total N/m): %s"
                  % (n, ", ".join("%g: %d %.3g" % (h["t_us"], h["n_tensile"], h["sum_fx_N_per_m"])
                                  for h in rh if h.get("n_tensile")) or "none"))


def summarize(path):
    rows = [json.loads(line) for line in open(path) if line.strip()]
    groups = {}
    for r in rows:
        if r.get("verification") or r.get("check") or r.get("status") != "ok" or not r.get("face_width_mm"):
            continue
        key = (r.get("case", "bar_wall"), r["element"], r["wall_model"], r.get("thickness_rel"),
               round(r.get("contact_slope_rel_E_over_hx") or 0.0, 3))
        groups.setdefault(key, {})[r["level"]] = r      # last line per level wins
    for (case, *key), lv in sorted(groups.items()):
        cs = Case(case)
        # the case name heads every group but bar_wall's (whose summary stays as it was)
        print("%s%s slab (thickness %.2f hy), wall %s%s" % (
              "" if case == "bar_wall" else case + ": ", key[0], key[2], key[1],
              ", penalty slope %.3g E/hx" % key[3] if key[1] == "contact" else ""))
        print("  lvl  nx x ny    hy_mm   length_mm  cl_len_mm  face_w_mm  body_w_mm  "
              "peeq_max (x, y mm)       peeq_ctr  peeq_crn  KE_J/m  IE_J/m  Wp_J/m  incs  ccx_s")
        for n in sorted(lv):
            r = lv[n]
            wp = (r["ie_final_J_per_m"] - r["elastic_energy_final_J_per_m"]
                  if "elastic_energy_final_J_per_m" in r and "ie_final_J_per_m" in r else None)
            wp = r.get("plastic_work_at_t_last_J_per_m", wp)
            print("  %-3d  %4d x %-3d %.4f  %9.4f  %9.4f  %9.4f  %9.4f  %6.4f (%.3f, %.3f)  "
                  "%8.4f  %8.4f  %6.1f  %6.1f  %6s  %5s  %5s"
                  % (n, r["nx"], r["ny"], r["hy_mm"], r["final_length_mm"],
                     r["centre_line_length_mm"], r["face_width_mm"], r["body_width_mm"],
                     r["peeq_max"], r["peeq_max_at_x_mm"], r["peeq_max_at_y_mm"],
                     r["peeq_centre_node"], r["peeq_corner_node"],
                     r.get("ke_final_J_per_m", float("nan")), r.get("ie_final_J_per_m", float("nan")),
                     fmt(wp, "%.1f"), r.get("increments"), r.get("ccx_time_s")))
        print("  centre-line nodal PEEQ at x [mm] = %s" % cs.profile_x_mm)
        for n in sorted(lv):
            print("  lvl %d: %s" % (n, " ".join(fmt(v, "%.3f") for v in lv[n]["peeq_profile_centre_nodes"])))
        if any("mean_vx_final_m_per_s" in lv[n] for n in lv):
            summarize_motion(lv, key[1])
        ns = sorted(lv)
        for k in range(len(ns) - 2):
            a, b, c = ns[k:k + 3]
            if b != 2 * a or c != 2 * b:
                continue
            for q in cs.richardson:
                if any(lv[m].get(q) is None for m in (a, b, c)):
                    continue
                rr = richardson(lv[a][q], lv[b][q], lv[c][q])
                vals = "%.4f / %.4f / %.4f" % (lv[a][q], lv[b][q], lv[c][q])
                if rr is None:
                    print("  levels %d/%d/%d %s (%s): not monotone, no extrapolation" % (a, b, c, q, vals))
                elif rr["extrapolated"] is None:
                    print("  levels %d/%d/%d %s (%s): differences do not shrink (observed order %.2f), "
                          "no extrapolation" % (a, b, c, q, vals, rr["order"]))
                else:
                    print("  levels %d/%d/%d %s (%s): observed order %.2f, extrapolated %.4f "
                          "(finest - extrapolated %+.4f)" % (a, b, c, q, vals, rr["order"],
                                                             rr["extrapolated"], rr["fine_minus_extrapolated"]))
    ver = [r for r in rows if r.get("verification") and r.get("status") == "ok"]
    if ver:
        print("verification runs (elastic = %s): wall force, contact end, energy"
              % sorted({r["verification"]["elastic"] for r in ver}))
    for r in ver:
        rh = r.get("wall_reaction_history", [])
        on = [h["t_us"] for h in rh if h["sum_fx_N_per_m"] > 0.0]
        eh = r.get("energy_history", [])
        tot = [h["ke_J_per_m"] + h["ie_J_per_m"] for h in eh]
        print("  level %d, wall %s, %g m/s, to %g us: force %.3g-%.3g N/m while in contact, last output "
              "with wall force %s us, KE + IE %.1f-%.1f J/m (start %.1f), KE at the end %.1f J/m"
              % (r["level"], r["wall_model"], r["verification"]["velocity"], r["verification"]["t_end"] * 1e6,
                 min([h["sum_fx_N_per_m"] for h in rh if h["sum_fx_N_per_m"] > 0.0] or [0.0]),
                 max([h["sum_fx_N_per_m"] for h in rh] or [0.0]), on[-1] if on else None,
                 min(tot or [0.0]), max(tot or [0.0]), r.get("energy_start_of_step_J_per_m", 0.0),
                 r.get("ke_final_J_per_m", 0.0)))
    return 0


# ---------------------------------------------------------------- main
def main():
    global C
    if len(sys.argv) == 3 and sys.argv[1] == "--summarize":
        return summarize(sys.argv[2])
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--case", default="bar_wall", choices=sorted(CASES),
                    help="problem data (CASES): bar_wall (default) or two_bars")
    ap.add_argument("--level", type=int, default=2,
                    help="mesh level k: NX1 k x floor(NY1 k + 1/2) elements on the half bar "
                         "(bar_wall 60 x 10, two_bars 45 x 7.5)")
    ap.add_argument("--element", default="C3D8R", help="C3D8R (default) or C3D8I / C3D8")
    ap.add_argument("--thickness-rel", type=float, default=1.0,
                    help="slab thickness in z as a multiple of hy (sets the stable increment if < hx)")
    ap.add_argument("--wall", default="contact", choices=["contact", "bc"],
                    help="contact (default): frictionless node-to-surface penalty contact with a "
                         "fixed plate; bc: u_x = 0 on the impact-face nodes for the whole run")
    ap.add_argument("--contact-slope-rel", type=float, default=1.0,
                    help="contact: linear pressure-overclosure slope as a multiple of E / hx")
    ap.add_argument("--contact-slope", type=float, default=None,
                    help="contact: linear pressure-overclosure slope [Pa/m] (overrides --contact-slope-rel)")
    ap.add_argument("--plate-faces", type=int, default=1,
                    help="contact: elements (master faces) of the wall plate along y (0: 3 ny)")
    ap.add_argument("--contact-tension", type=float, default=1e6,
                    help="contact: tension at large clearances [Pa] (ccx LINEAR second value)")
    ap.add_argument("--dt", type=float, default=1e-8, help="initial time increment [s] (ccx picks its own)")
    ap.add_argument("--max-inc", type=int, default=1000000)
    ap.add_argument("--n-out", type=int, default=None,
                    help="number of outputs (about; bar_wall 14, two_bars 20)")
    ap.add_argument("--t-end", type=float, default=None, help="verification runs only")
    ap.add_argument("--velocity", type=float, default=None, help="verification runs only")
    ap.add_argument("--elastic", action="store_true", help="verification runs only: no plasticity")
    ap.add_argument("--workdir", default=None, help="default /tmp/<case>_ccx/<job>")
    ap.add_argument("--jsonl", default=None, help="append the JSON line to this file")
    ap.add_argument("--outline", default=None, help="write the deformed outline (CSV, mm) here")
    ap.add_argument("--label", default=None, help="free text stored in the JSON line")
    ap.add_argument("--ccx", default=shutil.which("ccx") or "ccx")
    ap.add_argument("--timeout", type=float, default=None, help="wall-time limit for ccx [s]")
    ap.add_argument("--no-run", action="store_true", help="only write the deck")
    ap.add_argument("--parse-only", action="store_true", help="re-parse an existing run")
    args = ap.parse_args()
    C = Case(args.case)
    if args.n_out is None:
        args.n_out = C.n_out
    if args.t_end is None:
        args.t_end = C.t_end
    if args.velocity is None:
        args.velocity = C.velocity
    verif = args.elastic or args.velocity != C.velocity or args.t_end != C.t_end

    nx, ny = C.mesh_size(args.level)
    mesh = Mesh(nx, ny, args.thickness_rel * C.half_w / ny)
    if args.contact_slope is None:
        args.contact_slope = args.contact_slope_rel * C.young / mesh.hx
    scale = 2.0 / mesh.t            # half model, slab thickness t -> per metre of the full bar
    job = "%s_%s_l%d" % (C.name, args.element.lower(), args.level)
    if args.wall == "bc":
        job += "_bc"
    elif abs(args.contact_slope / (C.young / mesh.hx) - 1.0) > 1e-9:
        job += "_k%.3g" % (args.contact_slope / (C.young / mesh.hx))
    if args.wall == "contact" and args.plate_faces != 1:
        job += "_pf%d" % args.plate_faces
    if args.thickness_rel != 1.0:
        job += "_t%g" % args.thickness_rel
    if verif:
        job += "_verif"
    workdir = args.workdir or os.path.join("/tmp/%s_ccx" % C.name, job)
    os.makedirs(workdir, exist_ok=True)
    deck = os.path.join(workdir, job + ".inp")
    status, wall = "ok", 0.0
    env = dict(os.environ, OMP_NUM_THREADS="1", CCX_NPROC_EQUATION_SOLVER="1",
               CCX_NPROC_RESULTS="1", CCX_NPROC_STIFFNESS="1")
    args.out_freq = 1
    args.dt_stable = None
    if not args.parse_only:
        # probe: a short run tells ccx's stable time increment, from which the
        # print frequency for about n_out outputs follows
        t_end, args.t_end, args.out_freq = args.t_end, 1e-7, 10 ** 8
        probe = os.path.join(workdir, "probe")
        os.makedirs(probe, exist_ok=True)
        write_deck(os.path.join(probe, job + ".inp"), mesh, args)
        args.t_end = t_end
        plog = subprocess.run([args.ccx, "-i", job], cwd=probe, env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT).stdout.decode(errors="replace")
        m = re.search(r"SELECTED time increment:\s*([-+0-9.eE]+)", plog)
        if m:
            args.dt_stable = float(m.group(1))
            args.out_freq = max(1, int(round(args.t_end / (args.n_out * args.dt_stable))))
        else:
            args.out_freq = 1
        shutil.rmtree(probe, ignore_errors=True)
        write_deck(deck, mesh, args)
        if args.no_run:
            print(deck)
            return 0
        t0 = time.time()
        with open(os.path.join(workdir, job + ".log"), "w") as log:
            try:
                rc = subprocess.run([args.ccx, "-i", job], cwd=workdir, stdout=log,
                                    stderr=subprocess.STDOUT, env=env,
                                    timeout=args.timeout).returncode
            except subprocess.TimeoutExpired:
                rc, status = -1, "timeout after %.0f s" % args.timeout
        wall = time.time() - t0
        if rc != 0 and status == "ok":
            status = "ccx exit code %d" % rc
    logtext = open(os.path.join(workdir, job + ".log"), errors="replace").read()
    if "*ERROR" in logtext:
        status = "ccx " + logtext[logtext.index("*ERROR"):].splitlines()[0].strip()[:200]
    m = re.search(r"Total CalculiX Time:\s*([-+0-9.eE]+)", logtext)
    ccx_time = float(m.group(1)) if m else None
    m = re.search(r"SELECTED time increment:\s*([-+0-9.eE]+)", logtext)
    if m:
        args.dt_stable = float(m.group(1))
    if args.parse_only and os.path.exists(deck):
        m = re.search(r"FREQUENCY=(\d+)", open(deck).read())
        args.out_freq = int(m.group(1)) if m else None

    result = {
        "case": C.name, "code": "calculix-ccx 2.20", "model": "plane-strain slab",
        "element": args.element, "procedure": "explicit", "level": args.level,
        "nx": nx, "ny": ny, "hx_mm": mesh.hx * 1e3, "hy_mm": mesh.hy * 1e3,
        "thickness_rel": args.thickness_rel, "thickness_mm": mesh.t * 1e3,
        "n_elements": len(mesh.elements),
        "wall": ("u_x = 0 on every impact-face node (free in y, frictionless), whole run; "
                 "face nodes start at rest" if args.wall == "bc" else
                 "frictionless node-to-surface penalty contact with a fixed plate, slope %.3g Pa/m"
                 % args.contact_slope),
        "wall_model": args.wall,
        "plate_faces": (args.plate_faces or 3 * ny) if args.wall == "contact" else None, "contact_slope_Pa_per_m": args.contact_slope if args.wall == "contact" else None,
        "contact_slope_rel_E_over_hx": (args.contact_slope / (C.young / mesh.hx)
                                        if args.wall == "contact" else None),
        "label": args.label, "status": status,
    }
    if verif:
        result["verification"] = {"elastic": args.elastic, "velocity": args.velocity,
                                  "t_end": args.t_end}
    datfile = os.path.join(workdir, job + ".dat")
    if os.path.exists(datfile):
        res = analyse(parse_dat(datfile), mesh, args, scale)
        outline = res.pop("_outline", None)
        result.update(res)
        if args.outline and outline:
            with open(args.outline, "w") as f:
                f.write("# %s ccx level %d: deformed outline of the half bar (y >= 0) at "
                        "t = %s us: impact face from the axis up, then the edge y = W/2 to the "
                        "rear; x_mm, y_mm\n" % (C.name, args.level, res.get("t_last_us")))
                for x, y in outline:
                    f.write("%.5f,%.5f\n" % (x, y))
    # energies: ccx logs kinetic and internal energy of every explicit increment
    times = [float(x) for x in re.findall(r"actual total time=\s*([-+0-9.eE]+)", logtext)]
    eis = [float(x) for x in re.findall(r"^\s*internal energy\s*=\s*(\S+)", logtext, flags=re.M)]
    eks = [float(x) for x in re.findall(r"^\s*kinetic energy\s*=\s*(\S+)", logtext, flags=re.M)]
    n = min(len(times), len(eis), len(eks))
    hist = []
    if n:
        marks = [args.t_end * k / args.n_out for k in range(1, args.n_out + 1)]
        k = 0
        for i in range(n):
            if k < len(marks) and (times[i] >= marks[k] * (1 - 1e-9) or i == n - 1):
                hist.append({"t_us": round(times[i] * 1e6, 4), "ke_J_per_m": eks[i] * scale,
                             "ie_J_per_m": eis[i] * scale})
                k += 1
        m0 = re.search(r"initial energy \(at start of step\)\s*=\s*(\S+)", logtext)
        if m0:      # the face nodes start at rest (wall bc): less than ke_initial
            result["energy_start_of_step_J_per_m"] = float(m0.group(1)) * scale
        result["ke_final_J_per_m"] = eks[n - 1] * scale
        result["ie_final_J_per_m"] = eis[n - 1] * scale
        result["energy_source"] = "ccx log (x %.6g: half model, slab thickness)" % scale
        if "elastic_energy_final_J_per_m" in result:
            result["plastic_work_final_J_per_m"] = (result["ie_final_J_per_m"]
                                                    - result["elastic_energy_final_J_per_m"])
    result["energy_history"] = hist
    # increments: ccx prints every out_freq-th increment; the regular spacing of the
    # printed times gives the increment actually used (contact lowers it below
    # the Courant value printed in the log)
    result["increments"] = None
    if len(times) > 2 and args.out_freq:
        dt_eff = (times[-2] - times[0]) / ((len(times) - 2) * args.out_freq)
        result["dt_used_s"] = dt_eff
        # to the last .dat output (the run's end): the log's last printed
        # increment can be up to out_freq increments earlier
        t_run = result["t_last_us"] * 1e-6 if "t_last_us" in result else times[-1]
        result["increments"] = int(round(t_run / dt_eff))
    elif times and args.dt_stable:
        result["increments"] = int(round(times[-1] / args.dt_stable))
    result["dt_stable_initial_s"] = args.dt_stable
    if len(times) > 2:
        result["dt_last_s"] = times[-1] - times[-2]
    result["print_every_increments"] = args.out_freq
    bad = [s["t_us"] for s in result.get("shape_history", [])
           if not (s["length_mm"] > 0.0 and math.isfinite(s["length_mm"]))]
    if re.search(r"^\s*internal energy\s*=\s*-?nan", logtext, flags=re.M) or bad:
        result["status"] = "NaN: the explicit solution went unstable (first bad output %s us)" % (
            bad[0] if bad else "?")
    result["wall_s"] = round(wall, 1) if not args.parse_only else None
    result["ccx_time_s"] = round(ccx_time, 1) if ccx_time else None
    line = json.dumps(result)
    print(line)
    if args.jsonl:
        with open(args.jsonl, "a") as f:
            f.write(line + "\n")
    return 0 if result["status"] == "ok" else 1


if __name__ == "__main__":
    sys.exit(main())
