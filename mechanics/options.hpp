#pragma once
// Numerical options of the explicit SPH solid solver, with the defaults a scene
// gets when it does not set them. SI units.
#include <string>
#include <vector>

#include "sph/kernels.hpp"
#include "sph/vec.hpp"

namespace thermosph {

enum class DensityMode { Continuity, Summation };
enum class ContactMode {
  Fused,      ///< plain SPH across bodies: they weld on contact
  Unilateral  ///< inter-body pairs only push (compress), never pull: bodies can separate
};

/// How the viscosity coefficients are chosen per pair.
enum class ViscositySwitch {
  Constant,       ///< alpha and beta everywhere, at all times (the classic form)
  MorrisMonaghan  ///< per-particle alpha_j(t) with a source in compression (Morris & Monaghan 1997)
};

/// Monaghan & Gingold (1983) artificial viscosity, for approaching pairs (v_jk . r_jk < 0):
///   mu_jk = hbar v_jk.r_jk / (r_jk^2 + eta^2 hbar^2),  Pi_jk = (-a_jk cbar mu_jk + b_jk mu_jk^2) / rhobar.
/// Constant: a_jk = alpha, b_jk = beta. MorrisMonaghan: a_jk = (alpha_j + alpha_k)/2 (times the
/// Balsara factors if enabled), b_jk = (beta / alpha) a_jk, with alpha_j from
///   d alpha_j/dt = -(alpha_j - alpha_min) / tau_j + max(-div v_j, 0) (alpha - alpha_j),
///   tau_j = h_j / (decay c_j)
/// (Morris & Monaghan 1997, J. Comput. Phys. 136, 41, with the bounded source of Rosswog,
/// Davies, Thielemann & Piran 2000): the viscosity rises in a compression front over a
/// time of order h/|v_jk| and decays behind it within a few h/c; alpha is its ceiling.
struct ArtificialViscosity {
  double alpha = 1.0;  ///< linear (bulk) coefficient; the ceiling alpha_max with the switch, -
  double beta = 1.0;   ///< quadratic (von Neumann-Richtmyer) coefficient (at alpha_j = alpha), -
  double eta = 0.1;    ///< singularity guard as a fraction of h, -
  /// Constant by default: the switch, nearer the FE references at the seed resolution, does
  /// not converge under refinement in the plastic seed cases (README, Measured).
  ViscositySwitch switch_kind = ViscositySwitch::Constant;
  double alpha_min = 0.2;  ///< floor the switch decays to, -
  double decay = 0.2;      ///< decay rate in units of c/h (Morris & Monaghan: 0.1-0.2), -
  /// Balsara (1995) shear limiter: each row's coefficients times its own f before the pair
  /// mean, a_jk = (f_j a_j + f_k a_k)/2,
  /// f = |div v| / (|div v| + |curl v| + 1e-4 c/h): the viscosity fades where shear dominates.
  bool balsara = false;
  bool switched() const { return switch_kind == ViscositySwitch::MorrisMonaghan; }
};

/// Monaghan (2000) / Gray, Monaghan & Swift (2001) artificial stress against the
/// tensile instability: R = -epsilon sigma'/rho^2 on tensile principal stresses,
/// pair term f^n (R_j + R_k), f = W(r)/W(dp). epsilon = 0 switches it off.
/// Onset: Monaghan's f^n acts on every pair, at the nominal spacing too (f = 1 there);
/// Closer acts only on pairs nearer than the nominal spacing, with the weight
/// max(f^n - 1, 0): zero on the undisturbed lattice, the same slope in r as f^n where
/// pairs close up (the clumping the tensile instability makes).
enum class ArtificialStressOnset { Spacing, Closer };
struct ArtificialStress {
  double epsilon = 0.3;   ///< -
  double exponent = 4.0;  ///< n, -
  ArtificialStressOnset onset = ArtificialStressOnset::Closer;
  std::string reason;  ///< why this epsilon (a scene's "auto" resolves by geometry; the plan prints it)
};

/// Artificial heat flux (Monaghan 1992; Noh 1987):
///   de_j/dt += sum_k m_k (zeta_j + zeta_k)(e_j - e_k) r_jk.grad_j W_jk / (rhobar (r^2 + eta^2 hbar^2)),
///   zeta = g1 h c + g2 h^2 |div v|.  g1 = g2 = 0 switches it off (the default).
struct ArtificialHeat {
  double g1 = 0.0;  ///< -
  double g2 = 0.0;  ///< -
};

/// What the coordinates of a 2D scene mean (mechanics/geometry.hpp). In 3D (D = 3) the
/// geometry is the space itself and this stays PlaneStrain.
enum class Geometry {
  PlaneStrain,   ///< (x, y), per unit depth, eps_zz = 0
  Axisymmetric,  ///< (r, z) about the axis r = 0 (x = r, y = z), hoop strain rate v_r / r
  ThreeD         ///< (x, y, z): MechanicsState<3>
};

/// Which configuration the SPH sums run over (mechanics/total_lagrangian.hpp).
enum class Formulation {
  UpdatedLagrangian,  ///< kernels over the current positions, neighbours rebuilt as particles move (the default)
  TotalLagrangian  ///< kernels over the reference positions, fixed neighbours, F and the first Piola-Kirchhoff stress
};

/// Total-Lagrangian hourglass control (Ganzenmueller 2015, Comput. Methods Appl. Mech. Eng. 286, 87):
/// a pair force against the part of the motion the deformation gradient does not describe,
///   f_j^hg = -alpha E V0_j V0_k W0_jk / R_jk^2 (gamma_jk . n_jk) n_jk,
///   gamma_jk = (F_j + F_k)/2 (X_k - X_j) - (x_k - x_j),  n_jk = (x_k - x_j)/|x_k - x_j|,
/// R_jk = |X_k - X_j|, E the Young's modulus. alpha = 0 switches it off (the default).
/// Its work on the motion heats the pair (hourglass_work), taken with v^{n+1/2} like the
/// viscosity's: measured on the free ringing bar (tests/verification/test_total_lagrangian.cpp)
/// that bookkeeping leaves 3% (alpha = 1) to 7% (alpha = 5) of the energy unbalanced over 20
/// periods, and on bar_wall it stiffens the face (peak strain 0.23 -> 0.19 at alpha = 1).
/// Off, the ring keeps its balance to 1.4e-4 and shows no hourglass mode.
struct TotalLagrangianOptions {
  double hourglass = 0.0;  ///< alpha, -
};

struct MechanicsOptions {
  Formulation formulation = Formulation::UpdatedLagrangian;
  TotalLagrangianOptions total_lagrangian;
  Geometry geometry = Geometry::PlaneStrain;
  KernelKind kernel = KernelKind::CubicSpline;
  double h_factor = 1.3;   ///< h = h_factor * initial particle spacing, -
  double skin = 0.1;       ///< Verlet skin as a fraction of the support radius, -
  int reorder_every = 20;  ///< space-filling-curve reorder every N neighbour rebuilds
  DensityMode density = DensityMode::Continuity;
  ContactMode contact = ContactMode::Unilateral;
  bool kernel_correction = false;  ///< corrected gradient in the velocity gradient (Randles-Libersky)
  double xsph_epsilon = 0.0;       ///< XSPH (Monaghan 1989) transport smoothing, 0 = off
  ArtificialViscosity viscosity;
  ArtificialStress artificial_stress;
  ArtificialHeat artificial_heat;
  double cfl = 0.3;                ///< dt <= cfl * min h/(c + |v|)
  double cfl_acceleration = 0.25;  ///< dt <= cfl_acceleration * min sqrt(h/|a|)
  double dt_floor = 1e-14;         ///< a step below this is instability, s
  double max_density_ratio = 3.0;  ///< rho/rho0 outside [1/ratio, ratio] is a density collapse
  double max_energy_drift = 0.05;  ///< |energy balance drift| / initial energy above this is an instability
};

enum class WallKind {
  Ghost,      ///< mirror (ghost) particles, Randles & Libersky (1996)
  Repulsive,  ///< Monaghan (1994) Lennard-Jones boundary force
  Kinematic   ///< a unilateral velocity constraint, frictionless (kinematic_walls)
};

/// A rigid, stationary, planar wall: the half-space (x - point).normal < 0 is solid.
template <int D>
struct Wall {
  std::string name;
  Vec<D> point = Vec<D>::Zero();
  Vec<D> normal = Vec<D>::Zero();  ///< unit, pointing into the material
  WallKind kind = WallKind::Ghost;
  bool slip = true;       ///< free slip (mirror velocity) or no slip (reverse velocity)
  bool symmetry = false;  ///< symmetry plane: the mirror holds tension; a rigid wall only pushes
  /// Total-Lagrangian ghost wall: the face lets go column by column (release = "local")
  /// instead of the body as a whole (update_mirror_contacts).
  bool local_release = false;
  double strength = 0.0;  ///< repulsive: D of the LJ force, m^2/s^2 (0: (0.1 c)^2)
  double range = 0.0;     ///< repulsive: r0, m (0: half the particle spacing)
};

}  // namespace thermosph
