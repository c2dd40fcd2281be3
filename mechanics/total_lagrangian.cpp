// Total-Lagrangian SPH: reference configuration, deformation gradient, Piola forces.
// Equations and sign conventions: mechanics/total_lagrangian.hpp.
#include "mechanics/total_lagrangian.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mechanics/passes.hpp"
#include "mechanics/repulsive_law.hpp"
#include "sph/errors.hpp"
#include "sph/parallel.hpp"
#include "sph/partner_prefetch.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

namespace {

/// An image's key: its parent (high 32 bits) and its set of planes as a bit mask of wall
/// indices (low 32 bits; the scene has at most 32 walls, checked by the callers' planes).
inline std::uint64_t image_key(int parent, const std::array<int, 3>& through) {
  std::uint64_t mask = 0;
  for (int w : through)
    if (w >= 0) mask |= 1ull << w;
  return (static_cast<std::uint64_t>(parent) << 32) | mask;
}

/// The images of particle k in the symmetry planes `near` (wall indices, at most three):
/// one through each plane, each pair and the triple (a model's edges and corners), appended
/// to the ghost bookkeeping with the linear part R of each mirror map; those whose key is
/// in `held` (sorted; may be null) are left out.
template <int D>
void push_images(MechanicsState<D>& s, int k, const std::vector<int>& near,
                 const std::vector<std::uint64_t>* held = nullptr) {
  if (near.size() > 3)
    throw std::runtime_error("total Lagrangian: a particle lies within a kernel support of " +
                             std::to_string(near.size()) + " symmetry planes; at most three (a corner) can mirror it");
  for (unsigned mask = 1; mask < (1u << near.size()); ++mask) {
    std::array<int, 3> through{-1, -1, -1};
    Mat<D> reflection = Mat<D>::Identity();
    int count = 0;
    for (std::size_t i = 0; i < near.size(); ++i)
      if (mask & (1u << i)) {
        through[count++] = near[i];
        const Vec<D>& nrm = s.walls[near[i]].normal;
        reflection = (Mat<D>::Identity() - 2.0 * nrm * nrm.transpose()) * reflection;
      }
    if (held && std::binary_search(held->begin(), held->end(), image_key(k, through))) continue;
    s.ghost_parent.push_back(k);
    s.ghost_wall.push_back(through[0]);
    s.ghost_corner_walls.push_back({through[1], through[2]});
    s.reference.ghost_reflection.push_back(reflection);
  }
}

/// Image g's position: its parent's x mirrored through its planes.
template <int D>
Vec<D> image_of(const MechanicsState<D>& s, int g, const Vec<D>& x) {
  const Wall<D>& first = s.walls[s.ghost_wall[g]];
  Vec<D> image = mirror_in_plane<D>(x, first.point, first.normal);
  for (int w : s.ghost_corner_walls[g])
    if (w >= 0) image = mirror_in_plane<D>(image, s.walls[w].point, s.walls[w].normal);
  return image;
}

/// The planes that mirror a total-Lagrangian body: its symmetry planes and its rigid ghost
/// walls (unilateral mirrors, update_mirror_contacts).
template <int D>
std::vector<int> mirror_planes(const MechanicsState<D>& s) {
  if (s.walls.size() > 32) throw std::logic_error("total Lagrangian: more than 32 walls (image_key)");
  std::vector<int> planes;
  for (int w = 0; w < static_cast<int>(s.walls.size()); ++w)
    if (s.walls[w].kind == WallKind::Ghost) planes.push_back(w);
  return planes;
}

/// Row j's sum over its partners of V0_k (y_k - y_j) (x) grad_j W_jk at positions y (a pair
/// switched off has grad W = 0): at X the shape matrix M_j, at x the deformation
/// gradient's estimate times M_j (total_lagrangian_deformation's sum).
template <int D>
Mat<D> partner_sum(const ReferenceConfiguration<D>& ref, const Array<Vec<D>>& y, int j) {
  Mat<D> sum = Mat<D>::Zero();
  for (int e = ref.list.begin(j); e < ref.list.end(j); ++e) {
    const int k = ref.list.neighbours[e];
    sum.noalias() += (ref.volume[k] * (y[k] - y[j])) * ref.grad_w[e].transpose();
  }
  return sum;
}

/// W and dW/dr of the full list's upper entries (the half list's pairs) as the build
/// computes them, before they go into the half list's stencils (ReferenceConfiguration::
/// HalfList); per entry, the lower entries' unused.
struct UpperKernelValues {
  std::vector<double> w;      ///< W(|X_j - X_k|, hbar0)
  std::vector<double> dw_dr;  ///< dW/dr at |X_j - X_k|
};

/// The rigid ghost walls' bookkeeping at the build: each image's contact entry (the
/// parent's with the one rigid wall among its planes), one entry per (particle, wall),
/// every entry engaged, the rows that hold such an image. Throws naming the particle if
/// an image mirrors through two rigid walls, and naming the body if one lies behind a
/// rigid wall or near it without touching it.
template <int D>
void build_mirror_contacts(MechanicsState<D>& s, const UpperKernelValues& upper) {
  auto& ref = s.reference;
  auto& mc = ref.mirror;
  const auto& p = s.particles;
  const int n = p.real_count(), images = ref.images;
  const auto& x0 = p.template get<Field::ReferencePosition>();
  const auto& id = p.template get<Field::ParticleId>();
  const auto& body = p.template get<Field::BodyId>();
  mc = {};
  ref.image_contact.assign(images, -1);
  std::vector<int> entry_of(static_cast<std::size_t>(n) * s.walls.size(), -1);
  std::vector<int> group_of(s.bodies.size() * s.walls.size(), -1);
  for (int g = 0; g < images; ++g) {
    const int k = s.ghost_parent[g];
    int rigid = -1;
    for (int w : {s.ghost_wall[g], s.ghost_corner_walls[g][0], s.ghost_corner_walls[g][1]}) {
      if (w < 0 || s.walls[w].symmetry) continue;
      if (rigid >= 0)
        throw std::runtime_error("total Lagrangian: particle id " + std::to_string(id[k]) +
                                 " lies within a kernel support of two rigid ghost walls ('" + s.walls[rigid].name +
                                 "', '" + s.walls[w].name +
                                 "'); a particle meets at most one (use a symmetry plane "
                                 "or a repulsive or kinematic wall for the other)");
      rigid = w;
    }
    if (rigid < 0) continue;
    int& entry = entry_of[static_cast<std::size_t>(k) * s.walls.size() + rigid];
    if (entry < 0) {
      entry = static_cast<int>(mc.particle.size());
      const Wall<D>& wall = s.walls[rigid];
      mc.particle.push_back(k);
      mc.wall.push_back(rigid);
      int& group = group_of[body[k] * s.walls.size() + rigid];
      if (group < 0) {
        group = static_cast<int>(mc.group_body.size());
        mc.group_body.push_back(body[k]);
        mc.group_wall.push_back(rigid);
      }
      mc.group.push_back(group);
      mc.engaged.push_back(1);
      mc.engage_distance.push_back((x0[k] - wall.point).dot(wall.normal));
      mc.push.push_back(0.0);
    }
    ref.image_contact[g] = entry;
  }
  // A body near a rigid ghost wall must touch it: its images are reference partners, so
  // a gap would be read as material (the images stand where the body would be).
  for (int w = 0; w < static_cast<int>(s.walls.size()); ++w) {
    const Wall<D>& wall = s.walls[w];
    if (wall.kind != WallKind::Ghost || wall.symmetry) continue;
    std::vector<double> nearest(s.bodies.size(), 1e300);
    std::vector<bool> mirrored(s.bodies.size(), false);
    for (int j = 0; j < n; ++j) nearest[body[j]] = std::min(nearest[body[j]], (x0[j] - wall.point).dot(wall.normal));
    for (std::size_t c = 0; c < mc.particle.size(); ++c)
      if (mc.wall[c] == w) mirrored[body[mc.particle[c]]] = true;
    for (std::size_t b = 0; b < s.bodies.size(); ++b) {
      const double half = 0.5 * s.bodies[b].spacing.maxCoeff();
      if (nearest[b] < 0.0 || (mirrored[b] && nearest[b] > 1.05 * half)) {
        std::ostringstream msg;
        msg << "total Lagrangian: body '" << s.bodies[b].name << "' has particles " << nearest[b]
            << " m from rigid ghost wall '" << wall.name
            << "'; a body near the wall must touch it (its face on the plane: the nearest particles half a "
               "spacing, "
            << half << " m, in front of it), the wall's images being partners from t = 0";
        throw std::runtime_error(msg.str());
      }
    }
  }
  // The face contacts (within half a spacing along the normal of their body's nearest
  // layer: the particles that touch the wall) decide; each deeper one follows the face
  // contact of its group nearest to it in X (its column on a lattice): a deeper particle
  // never touches the wall, and left to itself it was re-engaged by a vibration after the
  // lift-off and held there with no partner left (measured on the elastic test bar).
  {
    std::vector<double> nearest(s.bodies.size(), 1e300);
    for (std::size_t c = 0; c < mc.particle.size(); ++c) {
      const int b = body[mc.particle[c]];
      nearest[b] = std::min(nearest[b], mc.engage_distance[c]);
    }
    std::vector<int> faces;
    for (std::size_t c = 0; c < mc.particle.size(); ++c) {
      const Vec<D>& nrm = s.walls[mc.wall[c]].normal;
      const int b = body[mc.particle[c]];
      const double spacing_n = s.bodies[b].spacing.cwiseProduct(nrm.cwiseAbs()).sum();
      if (mc.engage_distance[c] < nearest[b] + 0.5 * spacing_n) faces.push_back(static_cast<int>(c));
    }
    mc.leader.resize(mc.particle.size());
    for (std::size_t c = 0; c < mc.particle.size(); ++c) {
      double best = 1e300;
      for (int f : faces) {
        if (mc.group[f] != mc.group[c]) continue;
        const double d = (x0[mc.particle[f]] - x0[mc.particle[c]]).squaredNorm();
        if (d < best) {
          best = d;
          mc.leader[c] = f;
        }
      }
    }
  }
  std::vector<int> contact_of_row(n, -1);
  for (std::size_t c = 0; c < mc.particle.size(); ++c) contact_of_row[mc.particle[c]] = static_cast<int>(c);
  auto& pairs = mc.pairs;
  for (int j = 0; j < n; ++j) {
    bool listed = false;
    for (int e = ref.list.begin(j); e < ref.list.end(j); ++e) {
      const int k = ref.list.neighbours[e];
      if (k < n || ref.image_contact[k - n] < 0) continue;
      pairs.row.push_back(j);
      pairs.entry.push_back(e);
      pairs.row_contact.push_back(contact_of_row[j]);
      pairs.image_contact.push_back(ref.image_contact[k - n]);
      pairs.grad_w.push_back(ref.grad_w[e]);
      pairs.w.push_back(upper.w[e]);
      pairs.dw_dr.push_back(upper.dw_dr[e]);
      listed = true;
    }
    if (listed) mc.rows.push_back(j);
  }
  if (!mc.particle.empty()) {
    mc.f_offset.assign(n, Mat<D>::Zero());
    mc.wall_of_row.assign(n, -1);
    for (std::size_t c = 0; c < mc.particle.size(); ++c) mc.wall_of_row[mc.particle[c]] = mc.wall[c];
  }
}

/// The reference lists' stencils (sph/row_stencils.hpp), from list and grad_w (the half
/// list: its upper entries, with W and dW/dr): the rows that hold a rigid ghost wall's image pair (their kernel values
/// follow the engagement: apply_mirror_engagement) each with a stencil of its own.
template <int D>
void build_reference_stencils(ReferenceConfiguration<D>& ref, int n, const UpperKernelValues& upper) {
  const auto& list = ref.list;
  ref.stencils.build(
      n, D, [&](int j) { return list.begin(j); }, [&](int j) { return list.end(j); },
      [&](int e) { return list.neighbours[e]; }, [&](int e, int c) { return ref.grad_w[e][c]; }, ref.mirror.rows);
  // Per pair: grad_j W_jk (D), dW/dr, W.
  ref.half.stencils.build(
      n, D + 2, [&](int j) { return list.upper[j]; }, [&](int j) { return list.end(j); },
      [&](int e) { return list.neighbours[e]; },
      [&](int e, int c) { return c < D    ? ref.grad_w[e][c]
                                 : c == D ? upper.dw_dr[e]
                                          : upper.w[e]; }, ref.mirror.rows);
}

}  // namespace

template <int D>
void build_reference_configuration(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  const double support = kernel_support(s.options.kernel);
  double h_max = 0.0;
  {
    const auto& h = p.template get<Field::SmoothingLength>();
    for (int j = 0; j < n; ++j) h_max = std::max(h_max, h[j]);
  }
  // Symmetry planes and rigid ghost walls: the mirror images of the particles within a support of a plane are
  // fixed partners in the reference sums (ghost rows n, n + 1, ...: a particle near two or
  // three planes also has its images through each pair and the triple, as at a model's
  // edges and corners). Their state is their parent's, mirrored, every step.
  const std::vector<int> planes = mirror_planes(s);
  s.ghost_parent.clear();
  s.ghost_wall.clear();
  s.ghost_corner_walls.clear();
  ref.ghost_reflection.clear();
  {
    const auto& x0 = p.template get<Field::ReferencePosition>();
    for (int k = 0; k < n; ++k) {
      std::vector<int> near;
      for (int w : planes)
        if ((x0[k] - s.walls[w].point).dot(s.walls[w].normal) < support * h_max) near.push_back(w);
      push_images(s, k, near);
    }
  }
  const int ghosts = static_cast<int>(s.ghost_parent.size());
  p.resize(n, ghosts);  // keeps the real rows
  auto& x0 = p.template get<Field::ReferencePosition>();
  auto& m = p.template get<Field::Mass>();
  auto& h = p.template get<Field::SmoothingLength>();
  auto& body = p.template get<Field::BodyId>();
  const auto& id = p.template get<Field::ParticleId>();
  ref.images = ghosts;
  s.force_rebuild = true;             // a current-position list (conduction) indexed the old ghost rows
  for (int g = 0; g < ghosts; ++g) {  // the reference state of the images
    const int k = s.ghost_parent[g], row = n + g;
    x0[row] = image_of(s, g, x0[k]);
    m[row] = m[k];
    h[row] = h[k];
    body[row] = body[k];
  }
  const int all_rows = n + ghosts;
  // At t = 0 (or restored from a checkpoint, where Density has moved on) the reference
  // density is the material's: the scene starts every body at rho0. h stays h0 (the
  // kernel's, in X) throughout.
  ref.density.resize(all_rows);
  ref.volume.resize(all_rows);
  ref.smoothing_length.resize(all_rows);
  ref.hourglass_modulus.resize(all_rows);
  for (int j = 0; j < all_rows; ++j) {
    const Material& mat = s.materials[s.bodies[body[j]].material];
    ref.density[j] = mat.density;
    ref.volume[j] = m[j] / mat.density;
    ref.smoothing_length[j] = h[j];
    ref.hourglass_modulus[j] = s.options.total_lagrangian.hourglass * mat.youngs_modulus;
  }
  // All pairs within the support (rows: the real particles; columns: real and images),
  // then only those of the same body: bodies meet through contact, never through the
  // reference sums.
  NeighbourList all;
  build_neighbour_list<D>(x0, n, support * h_max, all);
  NeighbourList& list = ref.list;
  list.offsets.assign(n + 1, 0);
  list.neighbours.clear();
  for (int j = 0; j < n; ++j) {
    for (int e = all.begin(j); e < all.end(j); ++e) {
      const int k = all.neighbours[e];
      const double r = (x0[j] - x0[k]).norm();
      if (body[k] == body[j] && r < support * 0.5 * (ref.smoothing_length[j] + ref.smoothing_length[k]))
        list.neighbours.push_back(k);
    }
    list.offsets[j + 1] = static_cast<int>(list.neighbours.size());
  }
  list.radius = support * h_max;
  ++list.version;
  index_half_list(list);
  const std::size_t entries = list.entries();
  ref.grad_w.resize(entries);
  auto& half = ref.half;
  UpperKernelValues upper;
  upper.w.resize(entries);
  upper.dw_dr.resize(entries);
  ref.shape_inverse.resize(n);
  ref.piola_weighted.resize(all_rows);
  ref.step_length.assign(ref.smoothing_length.begin(), ref.smoothing_length.begin() + n);
  with_kernel<D>(s.options.kernel, [&](auto k) {
    using K = decltype(k);
    for (int j = 0; j < n; ++j)
      for (int e = list.begin(j); e < list.end(j); ++e) {
        const int q = list.neighbours[e];
        const Vec<D> r = x0[j] - x0[q];
        const double dist = r.norm(), hbar = 0.5 * (ref.smoothing_length[j] + ref.smoothing_length[q]);
        const double dw_dr = K::dw_dr(dist, hbar);
        ref.grad_w[e] = (dw_dr / dist) * r;
        if (e >= list.upper[j]) {
          upper.w[e] = K::w(dist, hbar);
          upper.dw_dr[e] = dw_dr;
        }
      }
  });
  half.reach = 0;
  for (int j = 0; j < n; ++j)
    for (int e = list.upper[j]; e < list.end(j); ++e)
      if (list.neighbours[e] < n) half.reach = std::max(half.reach, list.neighbours[e] - j);
  build_mirror_contacts(s, upper);
  build_reference_stencils(ref, n, upper);
  int singular = -1;
  for (int j = 0; j < n; ++j) {
    const Mat<D> shape = partner_sum(ref, x0, j);
    // A full lattice gives M = I; a free surface about 1/2 along its normal. A row with
    // fewer than D independent neighbour directions has no deformation gradient.
    if (!(std::abs(shape.determinant()) > 1e-3) && singular < 0) singular = j;
    ref.shape_inverse[j] = shape.inverse();
  }
  if (singular >= 0) {
    std::ostringstream msg;
    msg << "total Lagrangian: particle id " << id[singular] << " (body '" << s.bodies[body[singular]].name
        << "', X = " << x0[singular].transpose()
        << " m) has too few reference neighbours for a deformation gradient (|det M| <= 1e-3); "
           "a body needs at least two particles across in every direction";
    throw std::runtime_error(msg.str());
  }
  // Contact between bodies: each row's half spacing (a pair's r_c is the sum), the
  // Verlet skin and the law's strength; the pairs themselves are found at the first step.
  ref.contact_half_spacing.clear();
  ref.contact_built_at.clear();
  if (s.bodies.size() > 1) {
    ref.contact_half_spacing.resize(n);
    double half_max = 0.0;
    for (int j = 0; j < n; ++j) {
      ref.contact_half_spacing[j] = 0.5 * std::pow(s.bodies[body[j]].spacing.prod(), 1.0 / D);
      half_max = std::max(half_max, ref.contact_half_spacing[j]);
    }
    ref.contact_skin = half_max;  // r_c / 2 at the largest spacing
    ref.contact_strength = default_repulsive_strength(s);
  }
  refresh_reference_ghosts(s);
}

template <int D>
void refresh_reference_ghosts(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count(), ghosts = p.ghost_count();
  if (ghosts == 0) return;
  auto& x = p.template get<Field::Position>();
  auto& v = p.template get<Field::Velocity>();
  for (int g = 0; g < ghosts; ++g) {
    const int k = s.ghost_parent[g], row = n + g;
    x[row] = image_of(s, g, x[k]);
    v[row] = s.reference.ghost_reflection[g] * v[k];
  }
}

template <int D>
void append_current_images(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count(), images = ref.images;
  s.ghost_parent.resize(images);
  s.ghost_wall.resize(images);
  s.ghost_corner_walls.resize(images);
  ref.ghost_reflection.resize(images);
  // Every mirror plane: a rigid ghost wall, insulated as a symmetry plane is, whether its
  // images push or not (a released body's face is a free, adiabatic surface).
  const std::vector<int> planes = mirror_planes(s);
  if (!planes.empty()) {
    // The reference images by (parent, set of planes): a set they hold is not added again.
    std::vector<std::uint64_t> held(images);
    for (int g = 0; g < images; ++g)
      held[g] = image_key(s.ghost_parent[g], {s.ghost_wall[g], s.ghost_corner_walls[g][0], s.ghost_corner_walls[g][1]});
    std::sort(held.begin(), held.end());
    const auto& x = p.template get<Field::Position>();
    const auto& h = p.template get<Field::SmoothingLength>();
    const double support = kernel_support(s.options.kernel);
    for (int k = 0; k < n; ++k) {
      // Within reach of a real particle until the next build (the ghost walls' rule:
      // support h_k plus the skin, walls.cpp).
      std::vector<int> near;
      for (int w : planes)
        if ((x[k] - s.walls[w].point).dot(s.walls[w].normal) < support * h[k] + s.skin_distance) near.push_back(w);
      if (!near.empty()) push_images(s, k, near, &held);
    }
  }
  const int ghosts = static_cast<int>(s.ghost_parent.size());
  p.resize(n, ghosts);  // keeps the real rows and the reference images
  // The new rows: their parent's row (mass, h, body: what conduction reads through them),
  // mirrored; x and v follow in refresh_reference_ghosts.
  p.copy_rows(s.ghost_parent.data() + images, ghosts - images, n + images);
  auto& x0 = p.template get<Field::ReferencePosition>();
  for (int g = images; g < ghosts; ++g) x0[n + g] = image_of(s, g, x0[s.ghost_parent[g]]);
  refresh_reference_ghosts(s);
}

namespace {

/// Smallest singular value of F (sqrt of the smallest eigenvalue of F^T F).
template <int D>
double smallest_stretch(const Mat<D>& f) {
  const Mat<D> c = f.transpose() * f;
  if constexpr (D == 2) {
    const double half_trace = 0.5 * c.trace(), det = c.determinant();
    const double disc = std::sqrt(std::max(half_trace * half_trace - det, 0.0));
    return std::sqrt(std::max(half_trace - disc, 0.0));
  } else {
    Eigen::SelfAdjointEigenSolver<Mat<D>> eig;
    eig.computeDirect(c, Eigen::EigenvaluesOnly);
    return std::sqrt(std::max(eig.eigenvalues()(0), 0.0));
  }
}

/// 2 x 2 products and determinants on raw column-major arrays (a(r, c) = a[r + 2c]) with
/// the multiply-adds fused as Eigen's fixed-size expressions fuse them (the same bits as
/// those: checked on 2e5 random matrices and on the cases' outputs):
///   (a b)(r, c) = fma(a(r, 1), b(1, c), a(r, 0) b(0, c)),  det a = fma(a00, a11, -(a10 a01)).
inline void product_2x2(const double* a, const double* b, double* out) {
  for (int c = 0; c < 2; ++c)
    for (int r = 0; r < 2; ++r) out[r + 2 * c] = std::fma(a[r + 2], b[1 + 2 * c], a[r] * b[2 * c]);
}
inline double determinant_2x2(const double* a) { return std::fma(a[0], a[3], -(a[1] * a[2])); }

/// Four doubles in one register (GCC/Clang vector extension; SSE pairs where AVX is absent).
typedef double Lanes4 __attribute__((vector_size(32)));

/// The 2D deformation pass on raw rows (column-major 2 x 2: a(r, c) = a[r + 2c]), as the
/// work of a row sweep (rows [begin, end)), per row j:
///   F = (sum_k V_k (x_k - x_j) (x) grad_j W_jk) M^{-1} [+ offset],  Fdot = (sum_k V_k (v_k - v_j) (x) grad_j W_jk)
///   M^{-1}, J = det F,  L = Fdot F^{-1} (0 if J <= 0),  rho = rho0 / J,  step = h0 sigma_min(F).
/// Through Eigen's 2 x 2 expressions GCC ran the pair loop two lanes wide and kept the
/// row's sums on the stack, reading them back 256 bits wide from two 128-bit stores
/// (store-forwarding stalls: perf, 1 thread, half of the pass's samples in the row's end).
/// Here the pair loop is four lanes wide and the row's end in registers: 1 thread 38.1 ->
/// 33.2 ns per particle-step, 2 threads 19.5 -> 17.4 (bar_wall), the same bits out.
std::function<double(int, int)> plane_deformation_rows(const ReferenceConfiguration<2>& ref, const Array<Vec<2>>& xs,
                                                       const Array<Vec<2>>& vs, const Mat<2>* offset,
                                                       Array<Mat<2>>& F_rows, Array<Mat<2>>& L_rows,
                                                       std::vector<double>& rho_rows, std::vector<double>& step_rows) {
  const double* x = xs.data()->data();
  const double* v = vs.data()->data();
  // The list through its rows' stencils (sph/row_stencils.hpp): per entry k - j and
  // grad W, the values of list and grad_w in their order.
  const double* grad_x = ref.stencils.values(0);
  const double* grad_y = ref.stencils.values(1);
  const double* volume = ref.volume.data();
  const int* partner_offset = ref.stencils.offset();
  const int* span = ref.stencils.span();
  const double* shape_inverse = ref.shape_inverse.data()->data();
  const double* off = offset ? offset->data() : nullptr;
  const double* density = ref.density.data();
  const double* h0 = ref.smoothing_length.data();
  double* F_out = F_rows.data()->data();
  double* L_out = L_rows.data()->data();
  double* rho = rho_rows.data();
  double* step = step_rows.data();
  return [=](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      // Lanes (x_0, x_1, v_0, v_1): one 4-wide subtract, scale and two fused multiply-adds
      // per pair; column c of both sums in sum_c = (f_0c, f_1c, g_0c, g_1c).
      const Lanes4 at_j = {x[2 * j], x[2 * j + 1], v[2 * j], v[2 * j + 1]};
      Lanes4 sum_0 = {0.0, 0.0, 0.0, 0.0}, sum_1 = {0.0, 0.0, 0.0, 0.0};
      for (int e = span[2 * j]; e < span[2 * j + 1]; ++e) {
        const int k = j + partner_offset[e];
        const Lanes4 at_k = {x[2 * k], x[2 * k + 1], v[2 * k], v[2 * k + 1]};
        const Lanes4 d = volume[k] * (at_k - at_j);
        sum_0 += d * grad_x[e];
        sum_1 += d * grad_y[e];
      }
      const double f[4] = {sum_0[0], sum_0[1], sum_1[0], sum_1[1]}, g[4] = {sum_0[2], sum_0[3], sum_1[2], sum_1[3]};
      double fj[4], fd[4];
      product_2x2(f, shape_inverse + 4 * j, fj);
      product_2x2(g, shape_inverse + 4 * j, fd);
      if (off)
        for (int i = 0; i < 4; ++i) fj[i] += off[4 * j + i];
      // det F <= 0 (a particle turned inside out) gives rho <= 0 or inf: check_health stops
      // the run there with the particle; no inverse is taken of a singular F.
      const double jac = determinant_2x2(fj);
      double l[4] = {0.0, 0.0, 0.0, 0.0};
      if (jac > 0.0) {
        const double inv = 1.0 / jac;
        const double fi[4] = {fj[3] * inv, -fj[1] * inv, -fj[2] * inv, fj[0] * inv};  // F^{-1}
        product_2x2(fd, fi, l);
      }
      for (int i = 0; i < 4; ++i) {
        F_out[4 * j + i] = fj[i];
        L_out[4 * j + i] = l[i];
      }
      rho[j] = density[j] / jac;
    }
    // h0 sigma_min(F) in a loop of its own: its two dependent square roots, at the end of
    // each row's pair loop, were a quarter of this pass's samples (perf, 2 threads); here
    // the rows' roots overlap (1 thread 32.8 -> 30.2, 2 threads 18.2 -> 16.2 ns per
    // particle-step; the same bits).
    for (int j = begin; j < end; ++j) step[j] = h0[j] * smallest_stretch<2>(Eigen::Map<const Mat<2>>(F_out + 4 * j));
    return std::numeric_limits<double>::infinity();
  };
}

}  // namespace

template <int D>
RowSweep deformation_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const auto& list = ref.list;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  auto& F = p.template get<Field::DeformationGradient>();
  auto& L = p.template get<Field::VelocityGradient>();
  auto& rho = p.template get<Field::Density>();
  auto& step_length = s.reference.step_length;
  // The images' x and v (after the drift), before any row reads them as partners: ghost
  // rows, which no row sweep writes or reads as its own.
  refresh_reference_ghosts(s);
  const Mat<D>* offset = ref.mirror.f_offset.empty() ? nullptr : ref.mirror.f_offset.data();
  if constexpr (D == 2) {
    return {n, local_update_parallel_min(), plane_deformation_rows(ref, x, v, offset, F, L, rho, step_length)};
  } else {
    // The 3D rows through Eigen's forms, as the matrices they are.
    return {n, local_update_parallel_min(),
            [&ref, &list, offset, x = x.data(), v = v.data(), F = F.data(), L = L.data(), rho = rho.data(),
             step_length = step_length.data()](int begin, int end) {
              for (int j = begin; j < end; ++j) {
                Mat<D> f_sum = Mat<D>::Zero(), g_sum = Mat<D>::Zero();
                for (int e = list.begin(j); e < list.end(j); ++e) {
                  const int k = list.neighbours[e];
                  const double vk = ref.volume[k];
                  const Vec<D>& g = ref.grad_w[e];
                  f_sum.noalias() += (vk * (x[k] - x[j])) * g.transpose();
                  g_sum.noalias() += (vk * (v[k] - v[j])) * g.transpose();
                }
                const Mat<D> fj =
                    offset ? Mat<D>(f_sum * ref.shape_inverse[j] + offset[j]) : Mat<D>(f_sum * ref.shape_inverse[j]);
                const Mat<D> fdot = g_sum * ref.shape_inverse[j];
                F[j] = fj;
                const double jac = fj.determinant();
                // det F <= 0 (a particle turned inside out) gives rho <= 0 or inf: check_health stops
                // the run there with the particle; no inverse is taken of a singular F.
                L[j] = jac > 0.0 ? Mat<D>(fdot * fj.inverse()) : Mat<D>::Zero();
                rho[j] = ref.density[j] / jac;
                step_length[j] = ref.smoothing_length[j] * smallest_stretch<D>(fj);
              }
              return std::numeric_limits<double>::infinity();
            }};
  }
}

template <int D>
void deformation_images(MechanicsState<D>& s, double) {
  auto& ref = s.reference;
  const int n = s.particles.real_count();
  auto& F = s.particles.template get<Field::DeformationGradient>();
  for (int g = 0; g < ref.images; ++g) {  // an image's F: R F R^T
    const Mat<D>& reflection = ref.ghost_reflection[g];
    F[n + g] = reflection * F[s.ghost_parent[g]] * reflection.transpose();
  }
}

template <int D>
void total_lagrangian_deformation(MechanicsState<D>& s) {
  deformation_images(s, sweep_least(deformation_sweep(s)));
}

namespace {

/// Raw inputs of the total-Lagrangian force loop (rows: real particles).
template <int D>
struct PairInputs {
  const double *x, *x0, *v, *m, *rho, *c, *h0, *volume, *hg_modulus, *visc_g, *A, *F;
  double alpha, beta, eta2;
};

// The half-list pair loop of total_lagrangian_forces; Hourglass and PerRow (viscosity
// scales per row) are compile-time so the default loop carries neither. Per pair, with
// d = x_k - x_j, dv = v_k - v_j, r = |d|, the force on j (minus it on k):
//   V0_j V0_k (P_j M_j^{-T} + P_k M_k^{-T}) grad_j W_jk              (A_j = V0_j P_j M_j^{-T})
//   + m_j m_k Pi_jk dW/dr(R) d / r                                    (viscosity; dW/dr < 0)
//   - alpha E V0_j V0_k W_jk / R^2 (gamma . d / r) d / r               (hourglass)
// and the heat of each side, 1/2 f . dv (the pair's work on the motion is -f . dv).
//
// The pass's row sums: f (D), the viscous heat and, with the hourglass control only, its
// heat: D + 1 or D + 2 doubles a row. Without the control its column held zeros that the
// pair loop zeroed and added to and the rows' sweep read back, 8 bytes a row each way.
template <int D, bool Hourglass>
constexpr int tl_sum_stride = D + 1 + (Hourglass ? 1 : 0);

/// Whether the scene's momentum pass has the hourglass control (the pair loop's and the
/// rows' sweep's one test: the two agree on the sums' stride).
template <int D>
bool tl_hourglass(const MechanicsState<D>& s) {
  return s.options.total_lagrangian.hourglass > 0.0;
}

template <int D, bool Hourglass, bool PerRow>
void tl_force_block(const typename ReferenceConfiguration<D>::HalfList& half, int n, const PairInputs<D>& in,
                    RowAccumulator& sums, int t, int team) {
  constexpr int stride = tl_sum_stride<D, Hourglass>, DD = D * D;
  {
    // The block's sums zeroed just ahead of the rows that add to them (half.reach rows
    // past the row at hand, in pieces of 256 rows), not all at the start: at 1e6
    // particles a block zeroed at once left the cache before its rows were reached, and
    // every row's sums came from memory twice.
    const RowAccumulator::Block block = sums.claim_block(t, team);
    const auto mine = sums.view<stride>(t, block);
    int zeroed = block.begin;  // rows [block.begin, zeroed) are zero or hold their sums
    const double* __restrict x = in.x;
    const double* __restrict x0 = in.x0;
    const double* __restrict v = in.v;
    const double* __restrict A = in.A;
    const double* __restrict F = in.F;
    // The half list through its rows' stencils (ReferenceConfiguration::HalfList): per
    // pair k - j, then grad_j W_jk (D), dW/dr and W.
    const double* __restrict grad_0 = half.stencils.values(0);
    const double* __restrict grad_1 = half.stencils.values(1);
    const double* __restrict grad_2 = D > 2 ? half.stencils.values(2) : nullptr;
    const double* __restrict dw_dr = half.stencils.values(D);
    const double* __restrict w = half.stencils.values(D + 1);
    const auto grad_w = [=](int b, int e) { return b == 0 ? grad_0[e] : b == 1 ? grad_1[e] : grad_2[e]; };
    const int* __restrict partner_offset = half.stencils.offset();
    const int* __restrict span = half.stencils.span();
    // Locals for every array the loop reads: through `in` (or `half`) each would reload
    // after the accumulator's (rare, out-of-line) overflow call.
    const double* __restrict volume = in.volume;
    const double* __restrict mass = in.m;
    const double* __restrict h0 = in.h0;
    const double* __restrict sound = in.c;
    const double* __restrict density = in.rho;
    const double* __restrict visc_g = in.visc_g;
    const double* __restrict hg_modulus = in.hg_modulus;
    const double alpha = in.alpha, beta = in.beta, eta2 = in.eta2;
    // Each row's viscosity factors first, in a loop of their own that vectorises (it
    // stores nothing but this buffer; its square root and division sat on the pair loop's
    // longest latency chain, perf), then the pair loop proper with its stores to the
    // partners' rows. Four lanes: the half list's rows are about 8 entries long in 2D, and
    // with GCC's 8-lane gathers the split gained nothing (1 thread, pinned A/B: 78.6-81.9
    // against 77.2-80.0 ns per particle-step); with 4, 72.5-76.4 against 77.0-82.4, and in
    // full bar_wall runs (2 threads) this pass 0.402-0.407 s against 0.439-0.440. The same
    // bytes out (IEEE square root and division in either form).
    std::vector<double> visc_of_entry, pending_buffer;
    std::vector<int> pending_row_buffer;
    // The partners' fields at the list's leading edge (sph/partner_prefetch.hpp).
    constexpr int row_bytes = sizeof(double);
    const PartnerPrefetch<8> prefetch(half.reach, n,
                                      {{{x, D * row_bytes},
                                        {v, D * row_bytes},
                                        {A, DD * row_bytes},
                                        {volume, row_bytes},
                                        {mass, row_bytes},
                                        {h0, row_bytes},
                                        {sound, row_bytes},
                                        {density, row_bytes}}});
    const PartnerPrefetch<1> prefetch_switch(half.reach, n, {{{visc_g, row_bytes}}});
    const PartnerPrefetch<3> prefetch_hourglass(half.reach, n,
                                                {{{F, DD * row_bytes}, {x0, D * row_bytes}, {hg_modulus, row_bytes}}});
    for (int j = block.begin; j < block.end; ++j) {
      if (j + half.reach >= zeroed) {
        const int to = std::min(block.end, j + half.reach + 256);
        std::fill(mine.row(zeroed), mine.row(to), 0.0);
        zeroed = to;
      }
      prefetch(j);
      if constexpr (PerRow) prefetch_switch(j);
      if constexpr (Hourglass) prefetch_hourglass(j);
      double x_j[D], x0_j[D], v_j[D], A_j[DD], F_j[DD], acc[stride] = {};
      for (int a = 0; a < D; ++a) {
        x_j[a] = x[j * D + a];
        x0_j[a] = x0[j * D + a];
        v_j[a] = v[j * D + a];
      }
      for (int i = 0; i < DD; ++i) {
        A_j[i] = A[j * DD + i];
        F_j[i] = Hourglass ? F[j * DD + i] : 0.0;
      }
      const double vol_j = volume[j], m_j = mass[j], h_j = h0[j], c_j = sound[j], rho_j = density[j];
      const double g_j = PerRow ? visc_g[j] : 1.0, hg_j = Hourglass ? hg_modulus[j] : 0.0;
      const int row_begin = span[2 * j], row_length = span[2 * j + 1] - row_begin;
      if (static_cast<int>(visc_of_entry.size()) < row_length) {
        visc_of_entry.resize(row_length);
        pending_buffer.resize(static_cast<std::size_t>(row_length) * stride);
        pending_row_buffer.resize(row_length);
      }
      double* __restrict visc_row = visc_of_entry.data();
      double* __restrict pending_terms = pending_buffer.data();
      int* __restrict pending_rows = pending_row_buffer.data();
      int pending = 0;
      // Viscosity on closing pairs: mu = hbar min(v_jk . r_jk, 0) / (r^2 + eta^2 hbar^2),
      // Pi = g_jk (beta mu - alpha cbar) mu / rhobar; with u = hbar min(vd, 0) and
      // den = r^2 + eta^2 hbar^2 the force factor m_j m_k Pi dW/dr / r takes one division:
      //   m_j m_k g_jk dW/dr u (beta u - alpha cbar den) / (den^2 rhobar r).
#pragma omp simd simdlen(4)
      for (int i = 0; i < row_length; ++i) {
        const int e = row_begin + i, k = j + partner_offset[e];
        double r2 = 0.0, vd = 0.0;
        for (int a = 0; a < D; ++a) {
          const double d = x[k * D + a] - x_j[a], dv = v[k * D + a] - v_j[a];
          r2 += d * d;
          vd += dv * d;
        }
        const double hbar = 0.5 * (h_j + h0[k]);
        const double u = hbar * std::min(vd, 0.0), den = r2 + eta2 * hbar * hbar;
        const double g_jk = PerRow ? 0.5 * (g_j + visc_g[k]) : 1.0;
        const double r = std::sqrt(r2);
        const double inv = 1.0 / (den * den * 0.5 * (rho_j + density[k]) * r);
        visc_row[i] = m_j * mass[k] * g_jk * dw_dr[e] * u * (beta * u - alpha * 0.5 * (c_j + sound[k]) * den) * inv;
      }
      for (int e = row_begin, row_end = row_begin + row_length; e < row_end; ++e) {
        const int k = j + partner_offset[e];
        const double vol_k = volume[k];
        double d[D], dv[D], f[D];
        for (int a = 0; a < D; ++a) {
          d[a] = x[k * D + a] - x_j[a];
          dv[a] = v[k * D + a] - v_j[a];
        }
        // Stress (Eigen's column-major D x D: element (a, b) at a + b D).
        for (int a = 0; a < D; ++a) {
          double sum = 0.0;
          for (int b = 0; b < D; ++b) sum += (vol_k * A_j[a + b * D] + vol_j * A[k * DD + a + b * D]) * grad_w(b, e);
          f[a] = sum;
        }
        const double visc = visc_row[e - row_begin];
        double hg = 0.0;
        if constexpr (Hourglass) {
          // gamma = (F_j + F_k)/2 (X_k - X_j) - d, projected on d / r.
          double proj = 0.0, r0sq = 0.0, r2 = 0.0;
          for (int a = 0; a < D; ++a) r2 += d[a] * d[a];
          for (int a = 0; a < D; ++a) {
            double predicted = 0.0;
            for (int b = 0; b < D; ++b) {
              const double dx0 = x0[k * D + b] - x0_j[b];
              predicted += 0.5 * (F_j[a + b * D] + F[k * DD + a + b * D]) * dx0;
            }
            proj += (predicted - d[a]) * d[a];
            const double dx0 = x0[k * D + a] - x0_j[a];
            r0sq += dx0 * dx0;
          }
          hg = -0.5 * (hg_j + hg_modulus[k]) * vol_j * vol_k * w[e] * proj / (r0sq * r2);
        }
        double visc_heat = 0.0, hg_heat = 0.0;
        for (int a = 0; a < D; ++a) {
          visc_heat += visc * d[a] * dv[a];
          if constexpr (Hourglass) hg_heat += hg * d[a] * dv[a];
          f[a] += (visc + hg) * d[a];
          acc[a] += f[a];
        }
        acc[D] += 0.5 * visc_heat;
        if constexpr (Hourglass) acc[D + 1] += 0.5 * hg_heat;
        if (k < n) {  // an image's reaction goes to its symmetry plane
          // A partner in a later thread's block: its terms wait in this row's list, and
          // go to the accumulator's overflow after the row, in pair order (no call in
          // this loop: around one, GCC kept the row's sums and x_j, A_j on the stack,
          // 1 thread 83-85 against 74 ns per particle-step).
          double* out_k = k < block.end ? mine.row(k) : pending_terms + stride * pending++;
          if (k >= block.end) {
            pending_rows[pending - 1] = k;
            for (int i = 0; i < stride; ++i) out_k[i] = 0.0;
          }
          for (int a = 0; a < D; ++a) out_k[a] -= f[a];
          out_k[D] += 0.5 * visc_heat;
          if constexpr (Hourglass) out_k[D + 1] += 0.5 * hg_heat;
        }
      }
      double* row = mine.row(j);
      for (int i = 0; i < stride; ++i) row[i] += acc[i];
      for (int q = 0; q < pending; ++q) {  // 0 - f and 0 + h: the same values as in place
        double* slot = mine.target(pending_rows[q]);
        for (int i = 0; i < stride; ++i) slot[i] += pending_terms[stride * q + i];
      }
    }
  }
}

template <int D, bool Hourglass, bool PerRow>
void tl_force_pairs(const typename ReferenceConfiguration<D>::HalfList& half, int n, const PairInputs<D>& in,
                    RowAccumulator& sums, int threads) {
  sums.prepare(n, tl_sum_stride<D, Hourglass>, threads);
  ThreadTeam::get().run([&](int t, int team) { tl_force_block<D, Hourglass, PerRow>(half, n, in, sums, t, team); });
  sums.add_overflow();
}

/// Rigid ghost walls: the normal push of each contact's images on its particle, the
/// stress part of the pair forces (the viscosity, dissipative, left out), from this
/// pass's A (A_j = V0_j P_j M_j^{-T}; a pair switched off has grad W = 0):
///   push_j = n . sum over j's images k through the contact's wall of (V0_k A_j + V0_j A_k) grad_j W_jk,
/// positive when the wall pushes (n points into the material).
template <int D>
void mirror_push(MechanicsState<D>& s) {
  auto& ref = s.reference;
  auto& mc = ref.mirror;
  const int n = s.particles.real_count();
  const auto& A = ref.piola_weighted;
  for (std::size_t c = 0; c < mc.particle.size(); ++c) {
    const int j = mc.particle[c];
    Vec<D> force = Vec<D>::Zero();
    for (int e = ref.list.begin(j); e < ref.list.end(j); ++e) {
      const int k = ref.list.neighbours[e];
      if (k < n) continue;
      const int through = ref.image_contact[k - n];
      if (through < 0 || mc.wall[through] != mc.wall[c]) continue;
      force += (ref.volume[k] * A[j] + ref.volume[j] * A[k]) * ref.grad_w[e];
    }
    mc.push[c] = force.dot(s.walls[mc.wall[c]].normal);
  }
}

}  // namespace

template <int D>
void apply_mirror_engagement(MechanicsState<D>& s) {
  auto& ref = s.reference;
  const auto& mc = ref.mirror;
  const auto& pairs = mc.pairs;
  const auto& x0 = s.particles.template get<Field::ReferencePosition>();
  for (std::size_t i = 0; i < pairs.entry.size(); ++i) {
    const int j = pairs.row[i], e = pairs.entry[i], row = pairs.row_contact[i];
    const int i_half = e - ref.list.upper[j];  // its entry in row j's half stencil (an upper entry)
    const bool on = mc.engaged[pairs.image_contact[i]] && (row < 0 || mc.engaged[row]);
    ref.grad_w[e] = on ? pairs.grad_w[i] : Vec<D>::Zero();
    for (int a = 0; a < D; ++a) ref.half.stencils.own_value(j, i_half, a) = ref.grad_w[e][a];
    ref.half.stencils.own_value(j, i_half, D) = on ? pairs.dw_dr[i] : 0.0;
    ref.half.stencils.own_value(j, i_half, D + 1) = on ? pairs.w[i] : 0.0;
  }
  // The full list's stencils of their rows (each row its own: build_reference_stencils).
  for (int j : mc.rows) ref.stencils.refresh_row(j, ref.list.begin(j), [&](int e, int c) { return ref.grad_w[e][c]; });
  // The rows that hold such a pair: their shape matrices over the partners they have now
  // (first-order consistent either way). A face row without its images keeps its
  // free-surface neighbourhood (det M about 1/2): never singular.
  for (int j : mc.rows) ref.shape_inverse[j] = partner_sum(ref, x0, j).inverse();
}

template <int D>
void update_mirror_contacts(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& mc = s.reference.mirror;
  if (mc.particle.empty()) return;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  // release = "body" (the default): a body lets go of the wall when the wall's net push on
  // it (its contacts' pushes summed) has turned into a pull while the body moves away from
  // the wall (its momentum along the normal positive): lift-off. A push that changes sign
  // locally, or while the body still presses on (the impact's first microseconds), holds
  // the face: the held face until lift-off. (Released particle by particle before F was
  // kept continuous, the face chattered on and off the wall and bar_wall_tl_ghost went
  // unstable at 5.8 us; with the offsets, release = "local" below is stable.)
  const auto& v = p.template get<Field::Velocity>();
  const int groups = static_cast<int>(mc.group_body.size());
  std::vector<double> pull(groups, 0.0);
  std::vector<std::uint8_t> held(groups, 0);
  for (std::size_t c = 0; c < mc.particle.size(); ++c)
    if (mc.engaged[c]) {
      pull[mc.group[c]] -= mc.push[c];
      held[mc.group[c]] = 1;
    }
  std::vector<std::uint8_t> release(groups, 0);
  bool any = false;
  for (int g = 0; g < groups; ++g) any |= (release[g] = held[g] && pull[g] > 0.0);
  if (any) {  // is the body moving away? (its momentum, one pass over the particles)
    const auto& m = p.template get<Field::Mass>();
    const auto& body = p.template get<Field::BodyId>();
    std::vector<Vec<D>> momentum(s.bodies.size(), Vec<D>::Zero());
    for (int j = 0; j < n; ++j) momentum[body[j]] += m[j] * v[j];
    for (int g = 0; g < groups; ++g)
      release[g] = release[g] && momentum[mc.group_body[g]].dot(s.walls[mc.group_wall[g]].normal) > 0.0;
  }
  // release = "local": a face contact lets go when its column's push (its own and its
  // followers', summed onto the leader in one pass) is a pull while it moves away.
  const bool any_local = std::any_of(s.walls.begin(), s.walls.end(), [](const Wall<D>& w) { return w.local_release; });
  std::vector<double> column(any_local ? mc.particle.size() : 0, 0.0);
  if (any_local)
    for (std::size_t q = 0; q < mc.particle.size(); ++q) column[mc.leader[q]] += mc.push[q];
  auto column_pulls = [&](std::size_t c) {
    return column[c] < 0.0 && v[mc.particle[c]].dot(s.walls[mc.wall[c]].normal) > 0.0;
  };
  bool changed = false;
  for (std::size_t c = 0; c < mc.particle.size(); ++c) {
    if (mc.leader[c] != static_cast<int>(c)) continue;  // a deeper contact follows its face contact (below)
    const Wall<D>& wall = s.walls[mc.wall[c]];
    const double distance = (x[mc.particle[c]] - wall.point).dot(wall.normal);
    if (mc.engaged[c] && (wall.local_release ? column_pulls(c) : release[mc.group[c]])) {  // let go; remember where
      mc.engaged[c] = 0;
      mc.engage_distance[c] = distance;
      mc.last_release_time = s.time;
      ++mc.releases;
      changed = true;
    } else if (!mc.engaged[c] && distance <= mc.engage_distance[c]) {  // back where the wall held it
      mc.engaged[c] = 1;
      ++mc.engagements;
      changed = true;
    }
  }
  for (std::size_t c = 0; c < mc.particle.size(); ++c) mc.engaged[c] = mc.engaged[mc.leader[c]];
  if (changed) {
    // F continuous across the change of partners: the old estimate minus the new one, at
    // the positions of this step (the images' refreshed first), joins the offset.
    refresh_reference_ghosts(s);
    std::vector<Mat<D>> before(mc.rows.size());
    for (std::size_t i = 0; i < mc.rows.size(); ++i)
      before[i] = partner_sum(s.reference, x, mc.rows[i]) * s.reference.shape_inverse[mc.rows[i]];
    apply_mirror_engagement(s);
    for (std::size_t i = 0; i < mc.rows.size(); ++i)
      mc.f_offset[mc.rows[i]] +=
          before[i] - partner_sum(s.reference, x, mc.rows[i]) * s.reference.shape_inverse[mc.rows[i]];
  }
  // The wall holds its contacts by their images and every other particle at half a
  // spacing (the backstop, walls.cpp): a particle on the far side of the plane went
  // through it within one step.
  const auto& id = p.template get<Field::ParticleId>();
  for (int w = 0; w < static_cast<int>(s.walls.size()); ++w) {
    const Wall<D>& wall = s.walls[w];
    if (wall.kind != WallKind::Ghost || wall.symmetry) continue;
    // The nearest particle's distance first, in a loop many lanes wide (one row at a time,
    // with its early exit, this search was most of this step: two_bars, 2 threads, 1.1 ns
    // per particle-step); the exact test, in index order, only where one is within a
    // nanometre (rounding is ~1e-18 m here; a face particle sits half a spacing away).
    const double* xd = x.data()->data();
    const Vec<D> point = wall.point, normal = wall.normal;
    const double nearest = parallel_min(n, streaming_parallel_min(), [=](int begin, int end) {
      const double* __restrict x_ = xd;
      double least = std::numeric_limits<double>::infinity();
#pragma omp simd reduction(min : least)
      for (int j = begin; j < end; ++j) {
        double distance = 0.0;
        for (int a = 0; a < D; ++a) distance += (x_[j * D + a] - point[a]) * normal[a];
        least = std::min(least, distance);
      }
      return least;
    });
    if (!(nearest < 1e-9)) continue;
    int crossed = -1;
    for (int j = 0; j < n && crossed < 0; ++j)
      if ((x[j] - wall.point).dot(wall.normal) < 0.0) crossed = j;
    if (crossed >= 0) {
      std::ostringstream msg;
      msg << "particle id " << id[crossed] << " went through rigid ghost wall '" << wall.name << "' at step " << s.step
          << ", t = " << s.time
          << " s: the wall holds the particles within a kernel support of it at t = 0 by their images and "
             "every other at half a spacing, and this one went through it within one step (too fast an impact "
             "for the time step?)";
      throw InstabilityError(msg.str(), s.step, s.time, id[crossed]);
    }
  }
}

namespace {

/// The 2D rows [begin, end) of A_j = V0_j P_j M_j^{-T}, P_j = J_j sigma_j F_j^{-T} (sigma = S - p I in
/// the plane; P = 0 where J <= 0), on raw rows (column-major: a(r, c) = a[r + 2c]), the
/// products as Eigen's (product_2x2: the same bits). Through Eigen, GCC assembled each A_j
/// from two 128-bit halves on the stack and stored it 256 bits wide (a store-forwarding
/// stall: perf, 58% of this loop).
void plane_piola_block(const double* __restrict S, const double* __restrict pressure, const double* __restrict F,
                       const double* __restrict volume, const double* __restrict shape_inverse, double* __restrict A,
                       int begin, int end) {
  for (int j = begin; j < end; ++j) {
    const double* s3 = S + 9 * j;  // 3 x 3, column-major
    const double p = pressure[j];
    const double* f = F + 4 * j;
    const double jac = determinant_2x2(f);
    const double j_sigma[4] = {jac * (s3[0] - p), jac * s3[1], jac * s3[3], jac * (s3[4] - p)};
    double piola[4] = {0.0, 0.0, 0.0, 0.0};
    if (jac > 0.0) {
      const double inv = 1.0 / jac;
      const double f_inv_t[4] = {f[3] * inv, -f[2] * inv, -f[1] * inv, f[0] * inv};  // F^{-T}
      product_2x2(j_sigma, f_inv_t, piola);
    }
    const double* mi = shape_inverse + 4 * j;
    const double vol = volume[j];
    const double v_piola[4] = {vol * piola[0], vol * piola[1], vol * piola[2], vol * piola[3]};
    const double mi_t[4] = {mi[0], mi[2], mi[1], mi[3]};  // M^{-T}
    product_2x2(v_piola, mi_t, A + 4 * j);
  }
}

}  // namespace

template <int D>
RowSweep tl_row_inputs_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  const ArtificialViscosity& av = s.options.viscosity;
  // Per-row viscosity scales, as compute_forces takes them: g_j = f_j alpha_j / alpha with
  // the switch (f_j Balsara's factor or 1), f_j without; the pair takes (g_j + g_k)/2.
  const bool switched = av.switched(), per_row = switched || av.balsara;
  std::vector<double>& visc_g = s.scratch_viscosity_scale;
  visc_g.resize(per_row ? n + ref.images : 0);  // every row written (the images in tl_row_inputs_images)
  const double* S = p.template get<Field::DeviatoricStress>().data()->data();
  const double* pressure = p.template get<Field::Pressure>().data();
  const double* F = p.template get<Field::DeformationGradient>().data()->data();
  const double* volume = ref.volume.data();
  const double* shape_inverse = ref.shape_inverse.data()->data();
  double* A = ref.piola_weighted.data()->data();
  // The 3D rows through Eigen's forms, as the matrices they are.
  const Mat3* S_rows = p.template get<Field::DeviatoricStress>().data();
  const Mat<D>* F_rows = p.template get<Field::DeformationGradient>().data();
  const Mat<D>* shape_inverse_rows = ref.shape_inverse.data();
  Mat<D>* A_rows = ref.piola_weighted.data();
  const Mat<D>* grad = per_row ? p.template get<Field::VelocityGradient>().data() : nullptr;
  const double* c = p.template get<Field::SoundSpeed>().data();
  const double* h0 = ref.smoothing_length.data();
  const double* alpha_j = switched ? p.template get<Field::ViscosityAlpha>().data() : nullptr;
  double* g = visc_g.data();
  const double alpha = av.alpha;
  const bool balsara = av.balsara;
  return {n, local_update_parallel_min(), [=](int begin, int end) {
            // Per row: A_j = V0_j P_j M_j^{-T}, P_j = det F_j sigma_j F_j^{-T} (sigma in the D x D plane).
            if constexpr (D == 2) {
              plane_piola_block(S, pressure, F, volume, shape_inverse, A, begin, end);
            } else {
              for (int j = begin; j < end; ++j) {
                const Mat<D> sigma = S_rows[j].template topLeftCorner<D, D>() - pressure[j] * Mat<D>::Identity();
                const double jac = F_rows[j].determinant();
                const Mat<D> piola = jac > 0.0 ? Mat<D>(jac * sigma * F_rows[j].inverse().transpose()) : Mat<D>::Zero();
                A_rows[j] = volume[j] * piola * shape_inverse_rows[j].transpose();
              }
            }
            if (per_row)
              for (int j = begin; j < end; ++j) {
                const double f = balsara ? balsara_factor<D>(grad[j], c[j], h0[j]) : 1.0;
                g[j] = switched ? f * alpha_j[j] / alpha : f;
              }
            return std::numeric_limits<double>::infinity();
          }};
}

template <int D>
void tl_row_inputs_images(MechanicsState<D>& s, double) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  auto& A = ref.piola_weighted;
  auto& rho_rows = p.template get<Field::Density>();
  auto& c_rows = p.template get<Field::SoundSpeed>();
  std::vector<double>& visc_g = s.scratch_viscosity_scale;
  const bool per_row = s.options.viscosity.switched() || s.options.viscosity.balsara;
  // The images: A_g = R A_k R^T (P and M mirror alike), density and sound speed their
  // parent's, and the viscosity scale (invariant under a mirror).
  for (int g = 0; g < ref.images; ++g) {
    const int k = s.ghost_parent[g];
    const Mat<D>& reflection = ref.ghost_reflection[g];
    A[n + g] = reflection * A[k] * reflection.transpose();
    rho_rows[n + g] = rho_rows[k];
    c_rows[n + g] = c_rows[k];
    if (per_row) visc_g[n + g] = visc_g[k];
  }
}

template <int D>
void total_lagrangian_force_pairs(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& x0 = p.template get<Field::ReferencePosition>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& c = p.template get<Field::SoundSpeed>();
  const auto& F = p.template get<Field::DeformationGradient>();
  const ArtificialViscosity& av = s.options.viscosity;
  const double alpha = av.alpha, beta = av.beta, eta2 = av.eta * av.eta;
  const bool per_row = av.switched() || av.balsara;
  // Half list: each reference pair (j, k > j) once, its force added to j and subtracted
  // from k (momentum exact pair by pair); row j in registers, row k in the pass's
  // RowAccumulator (reproducible for a thread count).
  const int threads = ThreadTeam::get().size();
  RowAccumulator& sums = s.scratch_rows;
  PairInputs<D> in{x.data()->data(),
                   x0.data()->data(),
                   v.data()->data(),
                   m.data(),
                   rho.data(),
                   c.data(),
                   ref.smoothing_length.data(),
                   ref.volume.data(),
                   ref.hourglass_modulus.data(),
                   per_row ? s.scratch_viscosity_scale.data() : nullptr,
                   ref.piola_weighted.data()->data(),
                   F.data()->data(),
                   alpha,
                   beta,
                   eta2};
  const bool hourglass = tl_hourglass(s);
  auto pairs = hourglass ? (per_row ? tl_force_pairs<D, true, true> : tl_force_pairs<D, true, false>)
                         : (per_row ? tl_force_pairs<D, false, true> : tl_force_pairs<D, false, false>);
  pairs(ref.half, n, in, sums, threads);
  if (!ref.mirror.particle.empty()) mirror_push(s);
}

template <int D>
RowSweep tl_force_rows_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  // Per row, from the pair sums: a = f / m, the heating rate and the works. Raw pointers
  // taken by value and the optional hourglass work in a loop of its own, so the loop runs
  // many lanes wide: its five divisions per row, one at a time, were 5% of bar_wall's run
  // on 1 thread (perf). IEEE division: the same values in either form.
  const double dt = s.dt;
  const double* acc = s.scratch_rows.row(0);
  const double* mass = p.template get<Field::Mass>().data();
  double* acceleration = p.template get<Field::Acceleration>().data()->data();
  double* heating = p.template get<Field::ViscousHeatingRate>().data();
  double* energy = p.template get<Field::InternalEnergy>().data();
  double* viscous_work = p.template get<Field::ViscousWork>().data();
  const bool hourglass = tl_hourglass(s);  // its work field is allocated with it
  double* whg = hourglass ? p.template get<Field::HourglassWork>().data() : nullptr;
  // The sums' stride: the hourglass heat's column with the control only (tl_sum_stride).
  const auto rows = [=]<bool Hourglass>(int begin, int end) {
    constexpr int stride = tl_sum_stride<D, Hourglass>;
    const double* __restrict acc_ = acc;
    const double* __restrict mass_ = mass;
    double* __restrict acceleration_ = acceleration;
    double* __restrict heating_ = heating;
    double* __restrict energy_ = energy;
    double* __restrict viscous_work_ = viscous_work;
    const double dt_ = dt;
#pragma omp simd
    for (int j = begin; j < end; ++j) {
      const double mj = mass_[j], visc_heat = acc_[stride * j + D];
      const double hg_heat = Hourglass ? acc_[stride * j + D + 1] : 0.0;
      for (int d = 0; d < D; ++d) acceleration_[D * j + d] = acc_[stride * j + d] / mj;
      heating_[j] = visc_heat / mj;
      energy_[j] += dt_ * (visc_heat + hg_heat) / mj;
      viscous_work_[j] += dt_ * visc_heat / mj;
    }
    if constexpr (Hourglass)  // its work on the motion, taken from e (as the artificial stress's)
      for (int j = begin; j < end; ++j) whg[j] -= dt_ * acc_[stride * j + D + 1] / mass_[j];
    return std::numeric_limits<double>::infinity();
  };
  if (s.scratch_rows.stride() != (hourglass ? tl_sum_stride<D, true> : tl_sum_stride<D, false>))
    throw std::logic_error("tl_force_rows_sweep: the row sums are not the momentum pairs' (stride " +
                           std::to_string(s.scratch_rows.stride()) + ")");
  if (hourglass)
    return {n, streaming_parallel_min(),
            [rows](int begin, int end) { return rows.template operator()<true>(begin, end); }};
  return {n, streaming_parallel_min(),
          [rows](int begin, int end) { return rows.template operator()<false>(begin, end); }};
}

template <int D>
void total_lagrangian_forces(MechanicsState<D>& s) {
  tl_row_inputs_images(s, sweep_least(tl_row_inputs_sweep(s)));
  total_lagrangian_force_pairs(s);
  sweep_least(tl_force_rows_sweep(s));
}

template <int D>
void total_lagrangian_contact(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& m = p.template get<Field::Mass>();
  const auto& body = p.template get<Field::BodyId>();
  auto& a = p.template get<Field::Acceleration>();
  // Verlet skin: the pairs found within r_c + skin stay complete until some particle has
  // moved by half the skin.
  bool rebuild = ref.contact_built_at.size() != static_cast<std::size_t>(n);
  for (int j = 0; j < n && !rebuild; ++j)
    rebuild = (x[j] - ref.contact_built_at[j]).squaredNorm() > 0.25 * ref.contact_skin * ref.contact_skin;
  if (rebuild) {
    NeighbourList all;
    build_neighbour_list<D>(x, n, 4.0 * ref.contact_skin, all);  // r_c + skin <= 3 half_max: a margin
    ref.contact_pairs.clear();
    for (int j = 0; j < n; ++j)
      for (int e = all.upper[j]; e < all.end(j); ++e) {
        const int k = all.neighbours[e];
        if (k >= n || body[k] == body[j]) continue;  // bodies meet as real particles (an image is a plane's)
        const double reach = ref.contact_half_spacing[j] + ref.contact_half_spacing[k] + ref.contact_skin;
        if ((x[k] - x[j]).squaredNorm() < reach * reach) {
          ref.contact_pairs.push_back(j);
          ref.contact_pairs.push_back(k);
        }
      }
    ref.contact_built_at.assign(x.begin(), x.begin() + n);
  }
  // Few pairs (the contact faces): serial, in list order, so reproducible.
  double stored = 0.0;
  for (std::size_t i = 0; i < ref.contact_pairs.size(); i += 2) {
    const int j = ref.contact_pairs[i], k = ref.contact_pairs[i + 1];
    const Vec<D> d = x[k] - x[j];
    const double r = d.norm();
    const RepulsiveLaw law{0.5 * (ref.contact_half_spacing[j] + ref.contact_half_spacing[k]), ref.contact_strength};
    if (!(0.5 * r < law.r0)) continue;
    const double mu = 2.0 * m[j] * m[k] / (m[j] + m[k]);
    const Vec<D> f = (mu * law.acceleration(0.5 * r) / r) * d;  // on k, away from j
    a[j] -= f / m[j];
    a[k] += f / m[k];
    stored += 2.0 * mu * law.potential(0.5 * r);
  }
  s.energy.contact_energy = stored;
}

template <int D>
void current_configuration_kernels(MechanicsState<D>& s, bool restore) {
  if (s.options.reorder_every != 0)
    throw std::logic_error("current_configuration_kernels: a total-Lagrangian state must not reorder its rows");
  if (restore)
    restore_neighbours(s);
  else
    update_neighbours(s);
  const auto& p = s.particles;
  evaluate_pair_kernel<D>(s.options.kernel, p.template get<Field::Position>(), p.template get<Field::SmoothingLength>(),
                          s.neighbours, s.kernel);
}

#define THERMOSPH_INSTANTIATE(D)                                            \
  template void total_lagrangian_contact<D>(MechanicsState<D>&);            \
  template void current_configuration_kernels<D>(MechanicsState<D>&, bool); \
  template void build_reference_configuration<D>(MechanicsState<D>&);       \
  template void append_current_images<D>(MechanicsState<D>&);               \
  template void total_lagrangian_deformation<D>(MechanicsState<D>&);        \
  template RowSweep deformation_sweep<D>(MechanicsState<D>&);               \
  template void deformation_images<D>(MechanicsState<D>&, double);          \
  template void total_lagrangian_forces<D>(MechanicsState<D>&);             \
  template RowSweep tl_row_inputs_sweep<D>(MechanicsState<D>&);             \
  template void tl_row_inputs_images<D>(MechanicsState<D>&, double);        \
  template void total_lagrangian_force_pairs<D>(MechanicsState<D>&);        \
  template RowSweep tl_force_rows_sweep<D>(MechanicsState<D>&);             \
  template void update_mirror_contacts<D>(MechanicsState<D>&);              \
  template void apply_mirror_engagement<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
