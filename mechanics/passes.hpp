#pragma once
// The per-step passes of the explicit solver. Each is a loop over particles (and
// their neighbours) with OpenMP. The pair passes walk the half list (each pair once)
// and accumulate the k side through a RowAccumulator (sph/row_accumulator.hpp: each
// thread's own block of rows directly, later blocks' rows through an overflow list
// added in thread order); every global sum is taken serially in particle order. A run
// is reproducible for a fixed thread count.
#include "mechanics/state.hpp"
#include "sph/step.hpp"

namespace thermosph {

/// v += dt/2 a (the two half kicks of the kick-drift-kick leapfrog).
template <int D>
void half_kick(MechanicsState<D>& s);
template <int D>
RowSweep half_kick_sweep(MechanicsState<D>& s);  ///< its row-local form (sph/step.hpp), the plan's

/// XSPH transport velocity (Monaghan 1989): v^_j = v_j + eps sum_k m_k/rhobar_jk (v_k - v_j) W_jk.
template <int D>
void xsph_velocity(MechanicsState<D>& s);

/// x += dt v (or dt v^ with XSPH), then t += dt and the step count.
template <int D>
void drift(MechanicsState<D>& s);
/// Its row-local form: the sweep moves the rows, advance_clock (its finish) the clock.
template <int D>
RowSweep drift_sweep(MechanicsState<D>& s);
template <int D>
void advance_clock(MechanicsState<D>& s, double least);

/// Rebuild the CSR neighbour list and ghost set when some particle moved more
/// than half the skin since the last build (or on request); reorder along a
/// space-filling curve every `reorder_every` rebuilds. Always refreshes ghosts.
template <int D>
void update_neighbours(MechanicsState<D>& s);

/// The rebuild itself: ghost set, resize, ghost refresh, CSR list, position_at_build.
template <int D>
void build_ghosts_and_list(MechanicsState<D>& s);

/// After a restart: rebuild the list and ghost set exactly as they were built from
/// position_at_build (no reorder, rebuild count unchanged), ghosts at the current positions.
template <int D>
void restore_neighbours(MechanicsState<D>& s);

/// Ghost rows take their parent's state, mirrored in their wall:
/// x_g = x - 2 d n, v_g = R v (slip) or -v (no slip), S_g = R S R, R = I - 2 n n^T.
template <int D>
void refresh_ghosts(MechanicsState<D>& s);

/// W and grad W on every list entry (and the kernel correction if enabled).
template <int D>
void evaluate_kernels(MechanicsState<D>& s);

/// Velocity gradient and continuity rate (eq 13), over the half list; without the
/// kernel correction it evaluates W and grad W itself (upper entries only, see
/// PairKernel::lower_current):
///   L_j = (1/rho_j) sum_k m_k (v_k - v_j) (x) G_jk,   G = grad_j W_jk (or with L_j^corr),
///   drho_j/dt = sum_k m_k (v_j - v_k) . grad_j W_jk.
/// Under unilateral contact a pair of different bodies counts only while in contact
/// (closing, or compressive normal stress); the flag is kept for compute_forces.
template <int D>
void velocity_gradient(MechanicsState<D>& s);

/// Morris & Monaghan (1997) viscosity switch: advance each real particle's alpha_j
/// over dt from the compression (-div v = -tr L) of this step's velocity gradient
/// (equations in ArtificialViscosity). Ghost rows take their parent's alpha.
template <int D>
void update_viscosity_switch(MechanicsState<D>& s);
template <int D>
RowSweep viscosity_switch_sweep(MechanicsState<D>& s);  ///< its row-local form

/// Balsara (1995) shear limiter f = |div v| / (|div v| + |curl v| + 1e-4 c/h), in [0, 1).
template <int D>
double balsara_factor(const Mat<D>& velocity_gradient, double sound_speed, double smoothing_length);

/// rho += dt drho/dt (continuity) or rho_j = m_j W_jj + sum_k m_k W_jk (summation).
template <int D>
void integrate_density(MechanicsState<D>& s);
template <int D>
void density_summation(MechanicsState<D>& s);

/// EOS pressure, Jaumann trial stress, J2 radial return, plastic work, and the
/// internal energy (eq 15 in rate form): e += dt sigma_mid : D / rho, with
/// sigma_mid the average of the stresses before and after the step.
template <int D>
void update_stress(MechanicsState<D>& s);
/// Its row-local form: the sweep's least is the first row whose return mapping failed
/// (the row count or more: none); report_stress_failure, its finish, throws naming it.
template <int D>
RowSweep stress_sweep(MechanicsState<D>& s);
template <int D>
void report_stress_failure(MechanicsState<D>& s, double failed_row);

/// Momentum (eq 14) with artificial viscosity and artificial stress:
///   dv_j/dt = sum_k m_k (sigma_j/rho_j^2 + sigma_k/rho_k^2 - Pi_jk I + f_jk^n (R_j + R_k)) . grad_j W_jk,
/// viscous heating de_j/dt = 1/2 sum_k m_k Pi_jk v_jk . grad_j W_jk (added over dt),
/// the artificial stress's energy counterpart -1/2 sum_k m_k f^n v_jk.(R_j + R_k) grad_j W_jk,
/// and the power exchanged with ghost walls. Under unilateral contact the stress
/// term of an inter-body pair counts only where velocity_gradient found contact.
template <int D>
void compute_forces(MechanicsState<D>& s);

/// Artificial heat flux (see ArtificialHeat), added to e over dt.
template <int D>
void artificial_heat_flux(MechanicsState<D>& s);

/// Monaghan (1994) repulsive wall: for distance d < r0 to the wall plane,
///   a = D [(r0/d)^12 - (r0/d)^4] / d  along the wall normal.
template <int D>
void repulsive_walls(MechanicsState<D>& s);

/// Kinematic walls: a rigid, frictionless, unilateral constraint. With d_j = (x_j - p) . n
/// the particle's distance from the plane and c_j = |diag(dp) n| / 2 half its body's
/// spacing along the normal (a lattice body's boundary lies half a spacing beyond its
/// particles):
/// - capture (on v^{n+1/2}, before the drift): the normal velocity is raised to
///     u_j >= min((c_j - d_j) / dt, 0),
///   so that no particle comes nearer than c_j (one already nearer is held where it is,
///   never pushed out); the tangential velocity is kept (free slip). The kinetic energy
///   this removes, 1/2 m (|v'|^2 - |v|^2), is the wall's work (an inelastic capture of
///   the arriving particle: O(dp) of the impact energy, as a node's in an FE contact).
///   With XSPH the transport velocity is constrained alike.
/// - reaction (on a^{n+1}, after the forces): a held particle (d_j <= c_j) loses the
///   normal component of its acceleration into the wall, the wall's reaction; at rest on
///   the wall (v_n = 0) it does no work. It leaves as soon as its stress pulls it away.
template <int D>
void kinematic_wall_capture(MechanicsState<D>& s);
template <int D>
void kinematic_wall_reactions(MechanicsState<D>& s);
/// The reaction's row-local form: the least is -1 where some held particle is near its
/// wall (arm_kinematic_capture, the finish, then arms the next step's capture).
template <int D>
RowSweep kinematic_reaction_sweep(MechanicsState<D>& s);
template <int D>
void arm_kinematic_capture(MechanicsState<D>& s, double least);

/// The default strength D of Monaghan's repulsive law, (0.1 c)^2 with c the fastest
/// material's longitudinal speed at rho0, m^2/s^2: the repulsive walls' and the
/// total-Lagrangian contact's.
template <int D>
double default_repulsive_strength(const MechanicsState<D>& s);

/// The energy the repulsive walls store, sum_j m_j Phi(d_j) (walls.cpp), J (per depth in 2D).
template <int D>
double repulsive_wall_energy(const MechanicsState<D>& s);

/// The walls' work of this step into the energy accounts (serial, in order): the ghost
/// walls' power times dt, minus the change of the repulsive walls' stored energy.
template <int D>
void account_wall_work(MechanicsState<D>& s);

/// dt = min(cfl h/(c + |v|), cfl_a sqrt(h/|a|)) over real particles.
template <int D>
void compute_time_step(MechanicsState<D>& s);
/// Its row-local form: the sweep's least is the step, set_time_step its finish.
template <int D>
RowSweep time_step_sweep(MechanicsState<D>& s);
template <int D>
void set_time_step(MechanicsState<D>& s, double least);

/// Throw InstabilityError on a non-finite value, a density collapse or dt below the floor.
template <int D>
void check_health(MechanicsState<D>& s);
/// Its row-local form, two scans (each sweep's least is 0 when every row is sound, -1
/// when some row is not; its finish finds the first bad row and throws):
/// - the material state, after the stress update: density, pressure and stress finite,
///   rho/rho0 inside the bounds (state_health_sweep, report_state_health);
/// - the motion at the end of the step: position and velocity finite, dt above the
///   floor (health_sweep, report_health).
template <int D>
RowSweep state_health_sweep(MechanicsState<D>& s);
template <int D>
void report_state_health(MechanicsState<D>& s, double verdict);
template <int D>
RowSweep health_sweep(MechanicsState<D>& s);
template <int D>
void report_health(MechanicsState<D>& s, double verdict);

}  // namespace thermosph
