#pragma once
// Everything the explicit mechanics steps share: particles, neighbour list,
// cached kernel values, materials, walls and ghosts, clocks, energy ledger.
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "mechanics/material.hpp"
#include "mechanics/options.hpp"
#include "sph/neighbour_list.hpp"
#include "sph/pair_kernel.hpp"
#include "sph/particle_store.hpp"
#include "sph/row_accumulator.hpp"
#include "sph/row_stencils.hpp"

namespace thermosph {

/// One body: a block of particles of one material.
template <int D>
struct Body {
  std::string name;
  int material = 0;                          ///< index into MechanicsState::materials
  Vec<D> initial_velocity = Vec<D>::Zero();  ///< m/s
  Vec<D> spacing = Vec<D>::Zero();           ///< initial particle spacing per axis, m
  int particle_count = 0;
};

/// Running energy integrals, J (per unit depth in 2D).
struct EnergyAccounts {
  double wall_work = 0.0;              ///< work done by walls on the material
  double initial_total = 0.0;          ///< kinetic + internal at t = 0
  double heat_exchanged = 0.0;         ///< heat that entered through thermal boundaries (coupled runs; < 0: lost)
  double frozen_kinetic = 0.0;         ///< kinetic energy taken out when a cooling phase froze the particles
  double repulsive_wall_energy = 0.0;  ///< energy the repulsive walls store now (wall_work is minus its change)
  double contact_energy = 0.0;         ///< energy the total-Lagrangian contact between bodies stores now (in the total)
};

/// The reference configuration of a total-Lagrangian state (mechanics/total_lagrangian.hpp):
/// fixed neighbours and their kernel values at t = 0, never rebuilt.
template <int D>
struct ReferenceConfiguration {
  NeighbourList list;    ///< pairs within the support at t = 0, same body only, real rows
  Array<Vec<D>> grad_w;  ///< per entry (j, k): grad_j W(X_j - X_k, hbar0) (uncorrected), 1/m^(D+1)
  /// The half list (each pair (j, k > j) once, row by row in entry order) for the force
  /// pass, in stencils of its own (sph/row_stencils.hpp). Read through the full list's
  /// upper entries, with the lower ones' gaps between rows, grad W missed the cache at
  /// large sizes (perf at 307 200 particles: its load the force pass's hottest; 1 thread
  /// 122 ns per particle-step there against 72 at 4800; 81-88 with arrays of its own).
  /// W and dW/dr are read by the force pass only, so only its pairs keep them.
  struct HalfList {
    /// The largest k - j of a pair with k a real row: the rows a row's pairs reach ahead
    /// (the force pass zeroes its sums that far ahead of the row it is at).
    int reach = 0;
    /// The pairs: per row j its stencil, entry i of it row j's full-list upper entry
    /// list.upper[j] + i, with k - j, then grad_j W_jk (D; that entry's), dW/dr at
    /// |X_j - X_k| (1/m^(D+1)) and W(|X_j - X_k|, hbar0) (1/m^D). The rigid ghost walls'
    /// rows have their own.
    RowStencils stencils;
  } half;
  /// The full list as the deformation pass reads it: per entry k - j and grad_j W_jk (D)
  /// (sph/row_stencils.hpp; the same values as list and grad_w).
  RowStencils stencils;
  Array<Mat<D>> shape_inverse;            ///< per row: M_j^{-1}, M_j = sum_k V0_k (X_k - X_j) (x) grad_j W_jk
  std::vector<double> volume;             ///< per row: V0_j = m_j / rho0_j, m^D
  std::vector<double> density;            ///< per row: rho0_j, kg/m^3
  std::vector<double> smoothing_length;   ///< per row: h0_j, m
  std::vector<double> hourglass_modulus;  ///< per row: alpha E of its material, Pa
  Array<Mat<D>> piola_weighted;           ///< per row (and image), work array: V0_j P_j M_j^{-T}
  /// Per image (ghost row n + g) of a symmetry plane: the linear part R of its mirror map
  /// (a product of reflections I - 2 n n^T); its parent and planes are MechanicsState::ghost_*.
  Array<Mat<D>> ghost_reflection;
  /// The images of the reference sums: ghost rows [n, n + images), fixed at t = 0. A coupled
  /// scene's conduction list appends, after them, the images of the particles that have
  /// come within a support of a plane since (append_current_images); the mechanics never
  /// reads those.
  int images = 0;
  /// Per image: its entry in `mirror` (its parent's contact with its rigid wall), -1 for
  /// an image through symmetry planes only.
  std::vector<int> image_contact;
  /// Rigid walls met through mirror images (kind "ghost"; update_mirror_contacts): one
  /// contact per particle with images through such a wall, SoA.
  struct MirrorContacts {
    std::vector<int> particle;  ///< its real row
    std::vector<int> wall;      ///< the wall's index
    /// The face contact it follows (itself for a face contact: a particle that touches
    /// the wall; update_mirror_contacts).
    std::vector<int> leader;
    /// Its (body, wall) group: a body lets go of a wall as a whole (update_mirror_contacts).
    std::vector<int> group;
    std::vector<int> group_body, group_wall;  ///< per group: its body and its wall
    /// 1: its images are partners (the wall pushes it); 0: released, the wall lets it go.
    std::vector<std::uint8_t> engaged;
    /// A released face contact engages again when it comes back to this distance from the
    /// plane (where the wall last held it; its reference distance before any release), m.
    std::vector<double> engage_distance;
    /// The images' normal push on the particle at the last force pass (stress part), N
    /// (per unit depth in 2D); summed over a body's engaged contacts, below zero (with the
    /// body moving away) the body is released.
    std::vector<double> push;
    /// The reference pairs (j, image) of a rigid wall: a pair is a partner while both
    /// particle j and the image's parent are engaged; off, its kernel values are zero.
    struct Pairs {
      std::vector<int> row;            ///< its row j
      std::vector<int> entry;          ///< its list entry
      std::vector<int> row_contact;    ///< row j's contact (-1: none; then the image's decides)
      std::vector<int> image_contact;  ///< the image parent's contact
      Array<Vec<D>> grad_w;            ///< its kernel values at t = 0, to restore
      std::vector<double> w, dw_dr;
    } pairs;
    /// The rows that hold such a pair: their shape matrices follow the engaged set
    /// (recomputed when it changes).
    std::vector<int> rows;
    /// Per real row (allocated with the contacts): what F adds to its estimate. A release
    /// or an engagement changes a row's partners and with them its estimate of F (one
    /// sided at a free face, by 3% in F_nn at bar_wall's lift-off: a 2 GPa pressure jump);
    /// the difference of the two estimates at that instant is kept, so F stays continuous
    /// and moves on with the new estimate's increments (exact for every affine motion).
    Array<Mat<D>> f_offset;
    /// Per real row (allocated with the contacts): the wall it is a contact of, -1 for
    /// none. The others are held off the wall by a kinematic backstop (walls.cpp).
    std::vector<int> wall_of_row;
    double last_release_time = -1.0;  ///< s, -1: none yet
    long releases = 0;                ///< releases so far (a face contact let go)
    long engagements = 0;             ///< re-engagements so far (a released face contact back on the wall)
  } mirror;
  // Contact between bodies (total_lagrangian_contact): pairs of different bodies in the
  // current configuration, kept with a Verlet skin.
  std::vector<int> contact_pairs;            ///< (j, k) flattened, j < k, bodies differ, within reach at the build
  Array<Vec<D>> contact_built_at;            ///< positions at the last build
  std::vector<double> contact_half_spacing;  ///< per row: half its body's spacing (the pair's r_c is the sum)
  double contact_skin = 0.0;                 ///< m
  double contact_strength = 0.0;             ///< D of the pair law, m^2/s^2 (the repulsive walls' default)
  /// Per row: h0 times the smallest singular value of F, the length of the CFL condition
  /// (compute_time_step): a pair compressed to r = s R is s times closer in time too.
  std::vector<double> step_length;
};

template <int D>
struct MechanicsState {
  ParticleStore<D> particles;
  NeighbourList neighbours;
  PairKernel<D> kernel;
  std::vector<Material> materials;
  std::vector<Body<D>> bodies;
  std::vector<Wall<D>> walls;
  MechanicsOptions options;
  ReferenceConfiguration<D> reference;  ///< total Lagrangian only

  // Ghost bookkeeping: ghost row g = real_count + i mirrors real row ghost_parent[i]
  // in wall ghost_wall[i], and then, for a corner ghost, in the walls of
  // ghost_corner_walls[i] (-1: none; a plain mirror has none). Corner ghosts fill the
  // quadrant behind two perpendicular free-slip walls (e.g. an axisymmetric scene's axis
  // and its anvil) and, in 3D, the octant behind three (a quarter model on its anvil).
  std::vector<int> ghost_parent;
  std::vector<int> ghost_wall;
  std::vector<std::array<int, 2>> ghost_corner_walls;
  /// The distinct wall sets the ghosts mirror through ({ghost_wall, corner walls}), for
  /// the Verlet test.
  std::vector<std::array<int, 3>> ghost_wall_sets;

  // Verlet-skin neighbour maintenance.
  Array<Vec<D>> position_at_build;
  double search_radius = 0.0;  ///< support * h_max + skin, m
  double skin_distance = 0.0;  ///< m
  long rebuilds = 0;
  bool force_rebuild = true;
  double kernel_at_spacing_unit = 0.0;  ///< W(1/h_factor, h = 1): W(dp, h) = this / h^D

  // Clocks.
  double time = 0.0;
  double dt = 0.0;
  long step = 0;

  /// Whether the next step's kinematic capture may act (walls.cpp): set by the reaction
  /// pass, which proves otherwise when every particle its walls hold is farther from its
  /// reach than the next step can carry it. Derived, not checkpointed: true until a
  /// reaction pass has run (the capture then scans, and decides the same).
  bool kinematic_capture_armed = true;

  /// Unilateral contact: per neighbour entry, 1 if the inter-body pair is in contact.
  std::vector<unsigned char> contact_active;
  /// Per-row viscosity scale g_j of the force pass (real and ghost rows; forces.cpp).
  std::vector<double> scratch_viscosity_scale;
  /// The per-row sums of the half-list pair passes (sph/row_accumulator.hpp).
  RowAccumulator scratch_rows;
  /// Work array of a pass that needs one between the pair passes (geometry.cpp).
  std::vector<double> scratch_buffer;
  /// Per-thread pair terms of one row of the force pass.
  std::vector<double> scratch_pairs;

  EnergyAccounts energy;
  std::vector<int> index_of_id;  ///< particle id -> current row (rebuilt after reorders)
};

}  // namespace thermosph
