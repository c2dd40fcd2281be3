#pragma once
// Total-Lagrangian SPH for solids (Bonet & Lok 1999; Vignjevic, Reveles & Campbell 2006;
// Ganzenmueller 2015): every sum runs over the reference configuration X (the positions
// at t = 0) with neighbours and kernel values fixed at t = 0. The updated-Lagrangian
// scheme's tensile instability (rows pairing up across a flow in tension, README,
// Measured) cannot arise: no pair enters or leaves a kernel.
//
// Sign convention: tension positive; grad_j W_jk = dW/dr (X_j - X_k)/|X_j - X_k|, taken
// w.r.t. X_j; V0_j = m_j / rho0_j.
//
//   M_j = sum_k V0_k (X_k - X_j) (x) grad_j W_jk,          (shape matrix; first-order correction)
//   F_j = [sum_k V0_k (x_k - x_j) (x) grad_j W_jk] M_j^{-1},  exact for every affine motion
//   Fdot_j = [sum_k V0_k (v_k - v_j) (x) grad_j W_jk] M_j^{-1},  L_j = Fdot_j F_j^{-1},
//   rho_j = rho0_j / det F_j,
//   the Cauchy stress sigma_j from L_j by the updated-Lagrangian constitutive update
//   (Jaumann rate, J2 return, EOS: update_stress), P_j = det F_j sigma_j F_j^{-T},
//   m_j dv_j/dt = sum_k V0_j V0_k (P_j M_j^{-T} + P_k M_k^{-T}) grad_j W_jk + viscosity + hourglass.
// The momentum sum is -dE/dx_j of E = sum_j V0_j psi(F_j): its power is exactly
// -sum_j V0_j P_j : Fdot_j, the stress power update_stress puts into e (sigma : D / rho =
// P : Fdot / rho0), so the energy balance closes pair by pair.
//
// Artificial viscosity (Monaghan & Gingold 1983, on the reference pairs, as LAMMPS's
// SMD/TLSPH applies it): mu_jk = hbar0 v_jk.r_jk / (r_jk^2 + eta^2 hbar0^2) for closing pairs,
// Pi_jk = (-alpha cbar mu + beta mu^2) / rhobar, f_j = m_j m_k Pi_jk dW/dr(R_jk) (x_k - x_j)/r_jk.
// Hourglass control: TotalLagrangianOptions. The work both do on the motion heats the
// pair, half to each particle (viscous_work; hourglass_work), so the total is conserved in
// time-continuous form (booked with v^{n+1/2}, the stiff hourglass force leaves the
// leapfrog's first-order error: TotalLagrangianOptions).
#include "mechanics/state.hpp"
#include "sph/step.hpp"

namespace thermosph {

/// Build the reference configuration from ReferencePosition, Mass, SmoothingLength and the
/// materials' rho0: the images in the symmetry planes and rigid ghost walls (ghost rows; the
/// walls' contacts, update_mirror_contacts), pairs within the kernel
/// support of the same body, their kernel values, the shape matrices' inverses. Throws
/// std::runtime_error naming the particle if a shape matrix is singular (too few
/// neighbours, e.g. a body one particle thick) or a particle is near more than 3 planes.
template <int D>
void build_reference_configuration(MechanicsState<D>& s);

/// F, L = Fdot F^{-1}, rho = rho0 / det F on every real particle, and the time step's
/// length h0 times F's smallest singular value (h in the most compressed direction).
template <int D>
void total_lagrangian_deformation(MechanicsState<D>& s);
/// Its row-local form (each row's F, L, rho and step length from its partners' x and v,
/// which no step of its sweep may write: Step::neighbour_reads); the sweep's preparation
/// refreshes the images' x and v, deformation_images (its finish) gives them F.
template <int D>
RowSweep deformation_sweep(MechanicsState<D>& s);
template <int D>
void deformation_images(MechanicsState<D>& s, double least);

/// Symmetry planes: each image row (ghost n + g, the reference images and any a conduction
/// list appended) takes its parent's position and velocity, mirrored (x_g = the mirror point, v_g = R v_k). F, A,
/// density and sound speed follow in the passes that compute them.
template <int D>
void refresh_reference_ghosts(MechanicsState<D>& s);

/// The images a current-configuration list needs (the heat conduction of a coupled scene):
/// the reference images, then those of every particle now within support h + skin of a
/// symmetry plane through a set of planes the reference images do not hold (a particle
/// pressed towards the plane since t = 0), as ghost rows after the reference ones, their
/// x and v refreshed with them. The mechanics reads only the reference images.
template <int D>
void append_current_images(MechanicsState<D>& s);

/// Rigid ghost walls (kind "ghost"): a unilateral mirror. The wall's images are reference
/// partners of the particles within a support of it at t = 0 (as a symmetry plane's: the
/// face held on the plane with a whole kernel neighbourhood) while the wall pushes. A body
/// lets go of the wall (lift-off) when the images' net push on it turns into a pull while
/// the body moves away from the wall:
///   sum over the body's contacts j of push_j < 0  and  sum over the body of m_j v_j . n > 0,
/// push_j = n . (the stress part of the pair forces of j's images on j, MirrorContacts::push,
/// from the last force pass). A released particle engages again when it comes back to
/// where the wall last held it. A pair (j, image) is a partner while both j and the image's
/// parent are engaged (off, its kernel values are zero); the shape matrices of the rows
/// that hold such pairs are recomputed, and F is kept continuous across the change
/// (MirrorContacts::f_offset). With the wall's release = "local" each face contact lets go
/// on its own: when its column's push (its own and that of the deeper contacts following
/// it) is a pull while it moves away from the wall (v_j . n > 0), so a face may part in
/// places while the body presses elsewhere. Before the deformation pass (after the drift).
/// A particle that is not a contact is held at half a spacing by the wall's backstop
/// (walls.cpp, the kinematic capture and reaction); throws InstabilityError naming the
/// particle if one is found beyond the plane all the same.
template <int D>
void update_mirror_contacts(MechanicsState<D>& s);

/// The image pairs' kernel values and the shape matrices for MirrorContacts::engaged as it
/// stands (update_mirror_contacts; a checkpoint's restore, which restores the offsets).
template <int D>
void apply_mirror_engagement(MechanicsState<D>& s);

/// Momentum with the first Piola-Kirchhoff stress, artificial viscosity and hourglass
/// control, on the reference pairs; the viscous and hourglass work into e.
template <int D>
void total_lagrangian_forces(MechanicsState<D>& s);
/// The momentum pass in its three plan steps (total_lagrangian_forces runs them in order):
/// - the per-row inputs of the pair loop, row-local (sph/step.hpp): A_j = V0_j P_j M_j^{-T}
///   and the viscosity scales; tl_row_inputs_images, its finish, gives the images theirs
///   (A_g = R A_k R^T, density, sound speed and scale their parent's);
/// - the pair loop (and the rigid ghost walls' push), into the pass's row sums;
/// - per row from the sums, row-local: a = f / m, the heating rate, the works.
template <int D>
RowSweep tl_row_inputs_sweep(MechanicsState<D>& s);
template <int D>
void tl_row_inputs_images(MechanicsState<D>& s, double least);
template <int D>
void total_lagrangian_force_pairs(MechanicsState<D>& s);
template <int D>
RowSweep tl_force_rows_sweep(MechanicsState<D>& s);

/// Contact between bodies (more than one body): a central repulsive force on every pair of
/// particles of different bodies nearer than r_c = (dp_j + dp_k)/2 (the sum of their half
/// spacings), Monaghan's law (mechanics/repulsive_law.hpp) taken as for a wall half-way:
///   f_j = -mu_jk a(r/2) (x_k - x_j)/r,  a with r0 = r_c/2,  mu_jk = 2 m_j m_k / (m_j + m_k),
/// so that two mirror-image bodies meet exactly as one meets a repulsive wall on the
/// mirror plane. Frictionless, conservative: its stored energy 2 mu Phi(r/2) per pair is
/// part of the energy total (EnergyAccounts::contact_energy). Pairs found in the current
/// configuration with a Verlet skin of r_c/2.
template <int D>
void total_lagrangian_contact(MechanicsState<D>& s);

/// For the heat conduction of a coupled scene, which works in the current configuration:
/// the current-position neighbour list (Verlet skin, never reordered: the rows are the
/// reference rows) and its kernel values, in MechanicsState::neighbours and ::kernel.
/// `restore`: after a checkpoint, rebuild the list exactly as it was last built
/// (restore_neighbours) instead of testing the skin.
template <int D>
void current_configuration_kernels(MechanicsState<D>& s, bool restore = false);

}  // namespace thermosph
