#pragma once
// The geometry policy of the 2D mechanics: plane strain or axisymmetric (r, z).
//
// Axisymmetric scenes use area-weighted SPH (Petschek & Libersky 1993, J. Comput.
// Phys. 109, 76; Johnson, Stryk & Beissel 1996, Comput. Methods Appl. Mech. Eng. 139,
// 347): x = r, y = z, and every planar pass runs unchanged on the planar mass
//   m_j = M_j / (2 pi r_j) = rho_j A_j        (M_j the ring's mass, conserved; A_j its cross-section),
// so its sums are the planar derivatives d/dr, d/dz. The terms of the cylindrical
// equations those miss are steps of their own (only an axisymmetric plan has them):
//   L_thth = v_r / r                                         hoop strain rate
//   d rho/dt = -rho (L_rr + L_zz + v_r / r)                  continuity
//   a_r += (sigma_rr - sigma_thth) / (rho r),   a_z += sigma_rz / (rho r)   momentum
// with sigma = S - p I (tension positive); the stress update takes L_thth as its
// out-of-plane strain rate (plane strain: 0), and with it the hoop stress power
// sigma_thth L_thth in the energy. The artificial viscosity is isotropic (-q I), so it
// has no hoop term; the artificial stress's hoop terms are left out.
//
// L_thth is the kernel (Shepard) average of v_r / r, not the particle's own ratio: the
// latter let a particle-scale mode grow in the plastic zone at the axis (see
// axisymmetric_hoop_rate).
//
// The axis r = 0 is a symmetry plane (mirror ghosts, added by the scene reader; where it
// meets a free-slip wall, corner ghosts fill the quadrant behind both): v_r and sigma_rz
// odd, the rest even. Within kAxisBand h of the axis, where v_r / r and the hoop forces
// are 0/0, r is floored for the ratio and the hoop force is left out (sigma_rr =
// sigma_thth and sigma_rz = 0 on the axis).
//
// Masses, momenta and energies the reports sum are the rings' (kg, J); the wall
// power of the force pass (planar) is scaled by 2 pi r like the masses.
#include <vector>

#include "mechanics/state.hpp"
#include "sph/axis.hpp"  // kAxisBand, axis_radius

namespace thermosph {

/// "plane_strain" / "axisymmetric".
const char* geometry_name(Geometry g);
/// For people: "plane strain", "axisymmetric (r, z)", "3D".
const char* geometry_label(Geometry g);

/// The mass the ledgers sum (kinetic, internal, plastic energy; momentum; heat
/// capacity): the ring's in an axisymmetric state, else Field::Mass.
template <int D>
const std::vector<double>& conserved_mass(const MechanicsState<D>& s);

/// Axisymmetric step after the drift: m_j = M_j / (2 pi r_j) (r_j floored at the axis
/// band), so the planar passes see the particles' current cross-sections.
void axisymmetric_planar_mass(MechanicsState<2>& s);

/// Axisymmetric step after the velocity gradient: L_thth = <v_r / r> into
/// Field::HoopStrainRate, and its share of the continuity rate.
void axisymmetric_hoop_rate(MechanicsState<2>& s);

/// Axisymmetric step after the force passes: the hoop accelerations, and the wall
/// power scaled to the rings.
void axisymmetric_hoop_forces(MechanicsState<2>& s);

}  // namespace thermosph
