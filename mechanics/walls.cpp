#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "mechanics/geometry.hpp"
#include "mechanics/passes.hpp"
#include "mechanics/repulsive_law.hpp"
#include "mechanics/total_lagrangian.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
void refresh_ghosts(MechanicsState<D>& s) {
  // Total Lagrangian: images of symmetry planes only, their state the scheme's.
  if (s.options.formulation == Formulation::TotalLagrangian) {
    refresh_reference_ghosts(s);
    return;
  }
  auto& p = s.particles;
  const int n = p.real_count();
  auto& x = p.template get<Field::Position>();
  auto& v = p.template get<Field::Velocity>();
  auto& S = p.template get<Field::DeviatoricStress>();
  auto& id = p.template get<Field::ParticleId>();
  const int ghosts = static_cast<int>(s.ghost_parent.size());
  p.copy_rows(s.ghost_parent.data(), ghosts, n);  // ghost rows are [n, n + ghosts)
  parallel_blocks(ghosts, streaming_parallel_min(), [&](int begin, int end) {
    for (int i = begin; i < end; ++i) {
      const int g = n + i, j = s.ghost_parent[i];
      // The mirror in one wall, then (corner ghost) the mirror of that in the others.
      auto mirror = [&](const Wall<D>& w) {
        const double d = (x[g] - w.point).dot(w.normal);
        x[g] -= 2.0 * d * w.normal;
        const Mat<D> reflect = Mat<D>::Identity() - 2.0 * w.normal * w.normal.transpose();
        v[g] = w.slip ? Vec<D>(reflect * v[g]) : Vec<D>(-v[g]);
        Mat3 r3 = Mat3::Identity();
        r3.template topLeftCorner<D, D>() = reflect;
        S[g] = r3 * S[g] * r3;
      };
      mirror(s.walls[s.ghost_wall[i]]);
      for (int w : s.ghost_corner_walls[i])
        if (w >= 0) mirror(s.walls[w]);
      id[g] = -1 - id[j];  // ghosts are marked by negative ids
    }
  });
}

namespace {

// Whether the list built at position_at_build still holds every pair closer than the
// support (support h_max): it does while no pair's separation has changed by the skin,
// |d_j - d_k| < skin with d = x - x_build (Verlet). Two bounds, the smaller taken:
//  - real pairs: |d_j - d_k| <= |d_j - t| + |d_k - t| <= 2 D_t, D_t = max_j |d_j - t|,
//    for any t; t = the midrange of the displacements. A bar in flight moves every
//    particle, not its pairs: the plain test, 2 max |d_j|, rebuilt it for the flight.
//  - a real j with the ghost g of p through the walls W (fixed planes, reflections R_w):
//    d_g = R_W d_p. Such a pair is within reach only if j and p both lie within the
//    support of every wall of W (the ghost is behind them), so
//      |d_j - d_g| <= |d_j| + |d_p| <= 2 D_w   (D_w: the largest |d| among the particles
//    now within support h_max of wall w, any w of W), and also
//      |d_j - d_g| <= |d_j - t| + |R_W (d_p - t)| + |t - R_W t| <= 2 D_t + 2 sum_W |t . n_w|.
//  - the ghost set (the particles within support h + skin of a wall at the build) holds
//    every parent now within the support while those moved less than the skin normal
//    to the wall, which either bound below the skin implies (each side < skin / 2): so
//    every ghost wall is tested, also one that holds no ghost yet (a bar flying at it).
//    A corner set with no ghost at the build gains none: its particles would have to be
//    near all its walls now, so (by the single-wall tests) near them at the build.
template <int D>
bool neighbour_list_holds(const MechanicsState<D>& s) {
  const auto& p = s.particles;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const double skin = s.skin_distance;
  // The displacements' componentwise least and greatest since the build (exact: min, max).
  struct Bounds {
    double lo[D], hi[D];
  };
  const Bounds bounds = parallel_reduce<Bounds>(
      n, streaming_parallel_min(),
      [&](int begin, int end) {
        Bounds b;
        for (int a = 0; a < D; ++a) {
          b.lo[a] = 1e300;
          b.hi[a] = -1e300;
        }
        for (int j = begin; j < end; ++j)
          for (int a = 0; a < D; ++a) {
            const double d = x[j][a] - s.position_at_build[j][a];
            b.lo[a] = std::min(b.lo[a], d);
            b.hi[a] = std::max(b.hi[a], d);
          }
        return b;
      },
      [](Bounds a, const Bounds& b) {
        for (int i = 0; i < D; ++i) {
          a.lo[i] = std::min(a.lo[i], b.lo[i]);
          a.hi[i] = std::max(a.hi[i], b.hi[i]);
        }
        return a;
      });
  Vec<D> t;
  for (int a = 0; a < D; ++a) t[a] = 0.5 * (bounds.lo[a] + bounds.hi[a]);
  // D_t, and per ghost wall D_w.
  constexpr int kMaxWalls = 16;
  const int walls = std::min(static_cast<int>(s.walls.size()), kMaxWalls);
  const double reach = s.search_radius - s.skin_distance;  // support h_max at the build (h is fixed)
  // The largest displacement from the mean translation, overall and per ghost wall (max: exact).
  struct Reach {
    double dt2, all2, near2[kMaxWalls];
  };
  const Reach reach_of = parallel_reduce<Reach>(
      n, streaming_parallel_min(),
      [&](int begin, int end) {
        Reach r{0.0, 0.0, {}};
        for (int j = begin; j < end; ++j) {
          const Vec<D> d = x[j] - s.position_at_build[j];
          r.dt2 = std::max(r.dt2, (d - t).squaredNorm());
          r.all2 = std::max(r.all2, d.squaredNorm());
          for (int w = 0; w < walls; ++w)
            if (s.walls[w].kind == WallKind::Ghost && (x[j] - s.walls[w].point).dot(s.walls[w].normal) < reach)
              r.near2[w] = std::max(r.near2[w], d.squaredNorm());
        }
        return r;
      },
      [&](Reach a, const Reach& b) {
        a.dt2 = std::max(a.dt2, b.dt2);
        a.all2 = std::max(a.all2, b.all2);
        for (int w = 0; w < walls; ++w) a.near2[w] = std::max(a.near2[w], b.near2[w]);
        return a;
      });
  const double all2 = reach_of.all2;
  const double* near2 = reach_of.near2;
  const double d_t = std::sqrt(reach_of.dt2);
  if (!(2.0 * d_t < skin)) return false;
  auto holds = [&](const std::array<int, 3>& set) {
    double near_bound = 1e300, translation = 2.0 * d_t;
    for (int w : set) {
      if (w < 0) continue;
      // (beyond kMaxWalls walls, the largest |d| of all: the plain Verlet bound)
      near_bound = std::min(near_bound, 2.0 * std::sqrt(w < walls ? near2[w] : all2));
      translation += 2.0 * std::abs(t.dot(s.walls[w].normal));
    }
    return std::min(near_bound, translation) < skin;
  };
  // Every ghost wall, whether it holds ghosts now or not (a body flying at a wall has
  // none until it nears it), then the corner sets that hold ghosts.
  for (int w = 0; w < static_cast<int>(s.walls.size()); ++w)
    if (s.walls[w].kind == WallKind::Ghost && !holds({w, -1, -1})) return false;
  for (const auto& set : s.ghost_wall_sets)
    if (!holds(set)) return false;
  return true;
}

}  // namespace

template <int D>
void update_neighbours(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& h = p.template get<Field::SmoothingLength>();
  bool rebuild = s.force_rebuild || static_cast<int>(s.position_at_build.size()) != n;
  if (!rebuild) rebuild = !neighbour_list_holds(s);
  if (!rebuild) {
    refresh_ghosts(s);
    return;
  }
  const double support = kernel_support(s.options.kernel);
  const double h_max = *std::max_element(h.begin(), h.begin() + n);
  s.skin_distance = s.options.skin * support * h_max;
  s.search_radius = support * h_max + s.skin_distance;

  // Reorder along a Morton curve for cache locality (rows that are close in
  // space are close in memory), on the first build and every reorder_every builds.
  if (s.options.reorder_every > 0 && s.rebuilds % s.options.reorder_every == 0) {
    const auto perm = space_filling_curve_order<D>(p.template get<Field::Position>(), n, s.search_radius);
    p.permute_real(perm);
    const auto& id = p.template get<Field::ParticleId>();
    int max_id = 0;
    for (int j = 0; j < n; ++j) max_id = std::max(max_id, id[j]);
    s.index_of_id.assign(max_id + 1, -1);
    for (int j = 0; j < n; ++j) s.index_of_id[id[j]] = j;
  }

  build_ghosts_and_list(s);
}

template <int D>
void build_ghosts_and_list(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& h = p.template get<Field::SmoothingLength>();
  const double support = kernel_support(s.options.kernel);
  // Ghost set: the mirror of a particle at distance d lies d behind the wall, so
  // it is within reach of a real particle (at distance >= 0) whenever
  // d < support h; with the skin the set stays valid until the next rebuild.
  if (s.options.formulation == Formulation::TotalLagrangian) {
    // Total Lagrangian (its conduction list): the reference images stay the first ghost
    // rows, the current configuration's others follow them.
    append_current_images(s);
  } else {
    s.ghost_parent.clear();
    s.ghost_wall.clear();
    s.ghost_corner_walls.clear();
    const auto& x = p.template get<Field::Position>();
    const int walls = static_cast<int>(s.walls.size());
    auto near = [&](const Wall<D>& wall, int j) {
      return (x[j] - wall.point).dot(wall.normal) < support * h[j] + s.skin_distance;
    };
    for (int w = 0; w < walls; ++w) {
      const Wall<D>& wall = s.walls[w];
      if (wall.kind != WallKind::Ghost) continue;
      for (int j = 0; j < n; ++j)
        if (near(wall, j)) {
          s.ghost_parent.push_back(j);
          s.ghost_wall.push_back(w);
          s.ghost_corner_walls.push_back({-1, -1});
        }
    }
    // Corner ghosts: behind two (in 3D also three) mutually perpendicular free-slip walls
    // the quadrant (octant) holds the particle mirrored in each of them (the reflections
    // commute); without it a particle in the corner misses part of its kernel support.
    // The rigid wall goes first, so the pair's contact test treats the corner ghost as
    // that wall's (the symmetry planes hold tension). Pairs first, then triples, each in
    // ascending wall order.
    auto corner_wall = [&](int w) { return s.walls[w].kind == WallKind::Ghost && s.walls[w].slip; };
    auto perpendicular = [&](int a, int b) { return std::abs(s.walls[a].normal.dot(s.walls[b].normal)) <= 1e-12; };
    auto add_corner = [&](std::array<int, 3> set, int count) {
      // The first non-symmetry wall leads; the rest keep their order.
      std::stable_partition(set.begin(), set.begin() + count, [&](int w) { return !s.walls[w].symmetry; });
      for (int j = 0; j < n; ++j) {
        bool all = true;
        for (int i = 0; i < count; ++i) all = all && near(s.walls[set[i]], j);
        if (!all) continue;
        s.ghost_parent.push_back(j);
        s.ghost_wall.push_back(set[0]);
        s.ghost_corner_walls.push_back({set[1], count > 2 ? set[2] : -1});
      }
    };
    for (int a = 0; a < walls; ++a)
      for (int b = a + 1; b < walls; ++b)
        if (corner_wall(a) && corner_wall(b) && perpendicular(a, b)) add_corner({a, b, -1}, 2);
    if constexpr (D == 3)
      for (int a = 0; a < walls; ++a)
        for (int b = a + 1; b < walls; ++b)
          for (int c = b + 1; c < walls; ++c)
            if (corner_wall(a) && corner_wall(b) && corner_wall(c) && perpendicular(a, b) && perpendicular(a, c) &&
                perpendicular(b, c))
              add_corner({a, b, c}, 3);
  }
  s.ghost_wall_sets.clear();
  for (std::size_t i = 0; i < s.ghost_parent.size(); ++i) {
    const std::array<int, 3> set{s.ghost_wall[i], s.ghost_corner_walls[i][0], s.ghost_corner_walls[i][1]};
    if (std::find(s.ghost_wall_sets.begin(), s.ghost_wall_sets.end(), set) == s.ghost_wall_sets.end())
      s.ghost_wall_sets.push_back(set);
  }
  if (s.options.formulation != Formulation::TotalLagrangian) {
    p.resize(n, static_cast<int>(s.ghost_parent.size()));
    refresh_ghosts(s);
  }
  const auto& x = p.template get<Field::Position>();
  build_neighbour_list<D>(x, n, s.search_radius, s.neighbours);
  s.position_at_build.assign(x.begin(), x.begin() + n);
  ++s.rebuilds;
  s.force_rebuild = false;
}

template <int D>
void restore_neighbours(MechanicsState<D>& s) {
  // The list and ghost set a run held at its last rebuild are a function of the
  // positions at that rebuild: build them from position_at_build (no reorder), then
  // mirror the ghosts at the current positions, as the time step would.
  auto& x = s.particles.template get<Field::Position>();
  const int n = s.particles.real_count();
  if (static_cast<int>(s.position_at_build.size()) != n)
    throw std::logic_error("restore_neighbours: position_at_build does not match the particles");
  const Array<Vec<D>> current(x.begin(), x.begin() + n);
  std::copy(s.position_at_build.begin(), s.position_at_build.end(), x.begin());
  const long rebuilds = s.rebuilds;
  build_ghosts_and_list(s);
  s.rebuilds = rebuilds;
  auto& xx = s.particles.template get<Field::Position>();  // rows resized: refetch
  std::copy(current.begin(), current.end(), xx.begin());
  refresh_ghosts(s);
}

template <int D>
void repulsive_walls(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  auto& a = p.template get<Field::Acceleration>();
  for (const Wall<D>& w : s.walls) {
    if (w.kind != WallKind::Repulsive) continue;
    const RepulsiveLaw law{w.range, w.strength};
    parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
      for (int j = begin; j < end; ++j) {
        const double d = (x[j] - w.point).dot(w.normal);
        if (d < law.r0) a[j] += law.acceleration(d) * w.normal;
      }
    });
  }
}

template <int D>
double default_repulsive_strength(const MechanicsState<D>& s) {
  double c_max = 0.0;
  for (const auto& b : s.bodies)
    c_max = std::max(c_max, s.materials[b.material].longitudinal_speed(s.materials[b.material].density));
  return 0.01 * c_max * c_max;
}

template <int D>
double repulsive_wall_energy(const MechanicsState<D>& s) {
  const auto& x = s.particles.template get<Field::Position>();
  const auto& m = s.particles.template get<Field::Mass>();
  double total = 0.0;
  for (const Wall<D>& w : s.walls) {
    if (w.kind != WallKind::Repulsive) continue;
    const RepulsiveLaw law{w.range, w.strength};
    for (int j = 0; j < s.particles.real_count(); ++j) total += m[j] * law.potential((x[j] - w.point).dot(w.normal));
  }
  return total;
}

namespace {

/// Per body, c = |diag(dp) n| / 2: half its spacing along the wall's normal.
template <int D>
std::vector<double> kinematic_reach(const MechanicsState<D>& s, const Wall<D>& w) {
  std::vector<double> reach(s.bodies.size());
  for (std::size_t b = 0; b < s.bodies.size(); ++b) reach[b] = 0.5 * s.bodies[b].spacing.cwiseProduct(w.normal).norm();
  return reach;
}

/// A particle the wall holds: within round-off of its reach (where the capture put it) or nearer.
inline bool held(double d, double reach) { return d <= reach * (1.0 + 1e-9); }

/// Which particles wall w holds by the kinematic constraint: a kinematic wall every one;
/// a rigid ghost wall of the total-Lagrangian scheme those that are not its contacts
/// (its images meet only the particles within a kernel support of it at t = 0: a body
/// that folds onto the wall elsewhere, the rim of a bar at 1000 m/s, is held off it as
/// by a kinematic wall, its backstop); other walls none.
struct KinematicHold {
  bool any = false;
  const int* wall_of_row = nullptr;  // the rigid ghost wall's contacts: skipped
  int wall = -1;
  bool operator()(int j) const { return wall_of_row == nullptr || wall_of_row[j] != wall; }
};

template <int D>
KinematicHold kinematic_hold(const MechanicsState<D>& s, int w) {
  const Wall<D>& wall = s.walls[w];
  if (wall.kind == WallKind::Kinematic) return {true, nullptr, w};
  const bool rigid_ghost =
      wall.kind == WallKind::Ghost && !wall.symmetry && s.options.formulation == Formulation::TotalLagrangian;
  if (!rigid_ghost) return {};
  const auto& rows = s.reference.mirror.wall_of_row;
  return {true, rows.empty() ? nullptr : rows.data(), w};
}

/// How many rows j < n have `is(j)` = 1: threaded on the other passes' partition above
/// the streaming threshold, a simd loop below it (as the health check's scan).
template <class Predicate>
int count_rows(int n, const Predicate& is) {
  return parallel_reduce<int>(
      n, streaming_parallel_min(),
      [&](int begin, int end) {
        int count = 0;
#pragma omp simd reduction(+ : count)
        for (int j = begin; j < end; ++j) count += is(j);
        return count;
      },
      [](int a, int b) { return a + b; });
}

/// A wall's plane as raw numbers: the signed distance n . x - n . p of row j of a
/// positions array (the scans below; the serial loops keep Eigen's (x - p) . n and decide
/// exactly, so the scans are conservative by margins far above the round-off between the two).
template <int D>
struct RawPlane {
  double normal[D], offset = 0.0;
  explicit RawPlane(const Wall<D>& w) {
    for (int a = 0; a < D; ++a) {
      normal[a] = w.normal[a];
      offset += w.point[a] * w.normal[a];
    }
  }
  double distance(const double* x, int j) const {
    double d = -offset;
    for (int a = 0; a < D; ++a) d += x[j * D + a] * normal[a];
    return d;
  }
  double along(const double* v, int j) const {
    double u = 0.0;
    for (int a = 0; a < D; ++a) u += v[j * D + a] * normal[a];
    return u;
  }
};

/// How many particles wall w's capture may move this step (at least every one it moves):
/// those whose normal velocity (or transport velocity) is below the least allowed, within
/// 1e-6 of the speed that crosses the reach in one step. A branch-free scan on the other
/// passes' partition, so that a step where nothing is captured skips the serial loop
/// (serial: the capture's work is a sum in row order), which reads every row the other
/// thread wrote.
template <int D>
int capture_count(const MechanicsState<D>& s, const Wall<D>& w, const KinematicHold& holds,
                  const std::vector<double>& reach) {
  const auto& p = s.particles;
  const double* x = p.template get<Field::Position>().data()->data();
  const double* v = p.template get<Field::Velocity>().data()->data();
  const double* transport =
      s.options.xsph_epsilon > 0.0 ? p.template get<Field::XsphVelocity>().data()->data() : nullptr;
  const int* body = p.template get<Field::BodyId>().data();
  const double* r = reach.data();
  const double dt = s.dt;
  const RawPlane<D> plane(w);
  return count_rows(p.real_count(), [=](int j) -> int {
    const double reach_j = r[body[j]];
    const double least = std::min((reach_j - plane.distance(x, j)) / dt, 0.0) + 1e-6 * reach_j / dt;
    return holds(j) & ((plane.along(v, j) < least) | (transport != nullptr && plane.along(transport, j) < least));
  });
}

/// Whether some particle a wall holds is nearer its reach than the next step can carry it
/// (then the next capture may act, and this step's reaction may: a held particle is within
/// 1e-9 of its reach). The step (compute_time_step) bounds each particle's next displacement:
/// dt <= cfl h_j / (c_j + |v_j|) and dt^2 |a_j| <= cfl_a^2 h_j, so |v_j + dt/2 a_j| dt <=
/// (cfl + cfl_a^2 / 2) h_j (h_j: its step length, h0 times F's smallest stretch in the
/// total-Lagrangian scheme); 1% is added. With XSPH the transport velocity is not bounded so:
/// always near. Per block of rows (the reaction's sweep takes it chunk by chunk).
template <int D>
struct NearTest {
  bool always = false;
  const double *x = nullptr, *h = nullptr;
  const int* body = nullptr;
  double carry = 0.0;
  explicit NearTest(const MechanicsState<D>& s) {
    const auto& p = s.particles;
    const bool total_lagrangian = s.options.formulation == Formulation::TotalLagrangian;
    always = s.options.xsph_epsilon > 0.0 ||
             (total_lagrangian && static_cast<int>(s.reference.step_length.size()) < p.real_count());
    x = p.template get<Field::Position>().data()->data();
    h = total_lagrangian ? s.reference.step_length.data() : p.template get<Field::SmoothingLength>().data();
    body = p.template get<Field::BodyId>().data();
    carry = 1.01 * (s.options.cfl + 0.5 * s.options.cfl_acceleration * s.options.cfl_acceleration);
  }
  /// Some row of [begin, end) that wall w holds is near (reach: per body).
  bool any(const Wall<D>& w, const KinematicHold& holds, const double* reach, int begin, int end) const {
    if (always) return true;
    const RawPlane<D> plane(w);
    const double* __restrict x_ = x, * __restrict h_ = h;
    const int* __restrict body_ = body;
    int count = 0;
#pragma omp simd reduction(+ : count)
    for (int j = begin; j < end; ++j) count += holds(j) & (plane.distance(x_, j) - reach[body_[j]] < carry * h_[j]);
    return count > 0;
  }
};

}  // namespace

template <int D>
void kinematic_wall_capture(MechanicsState<D>& s) {
  if (!s.kinematic_capture_armed) return;  // the last reaction pass proved nothing can be captured
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  auto& v = p.template get<Field::Velocity>();
  Array<Vec<D>>* transport = s.options.xsph_epsilon > 0.0 ? &p.template get<Field::XsphVelocity>() : nullptr;
  const auto& m = conserved_mass(s);  // the rings' in an axisymmetric state
  const auto& body = p.template get<Field::BodyId>();
  const double dt = s.dt;
  double work = 0.0;
  for (int wi = 0; wi < static_cast<int>(s.walls.size()); ++wi) {
    const Wall<D>& w = s.walls[wi];
    const KinematicHold holds = kinematic_hold(s, wi);
    if (!holds.any) continue;
    const std::vector<double> reach = kinematic_reach(s, w);
    if (capture_count(s, w, holds, reach) == 0) continue;
    // Serial, in row order: the work is a sum (reproducible).
    for (int j = 0; j < n; ++j) {
      if (!holds(j)) continue;
      const double d = (x[j] - w.point).dot(w.normal);
      const double least = std::min((reach[body[j]] - d) / dt, 0.0);  // the lowest normal velocity allowed
      const double u = v[j].dot(w.normal);
      if (u < least) {
        const Vec<D> before = v[j];
        v[j] += (least - u) * w.normal;
        work += 0.5 * m[j] * (v[j].squaredNorm() - before.squaredNorm());
      }
      if (transport) {
        const double ut = (*transport)[j].dot(w.normal);
        if (ut < least) (*transport)[j] += (least - ut) * w.normal;
      }
    }
  }
  s.energy.wall_work += work;
}

template <int D>
RowSweep kinematic_reaction_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  // Per wall that holds particles: its hold and its reach per body; NearTest per chunk
  // of rows. With no particle of the chunk near (a held particle is within 1e-9 of its
  // reach, far nearer than the step can carry one), none of them is held, and the chunk's
  // reaction loop is skipped.
  struct Held {
    Wall<D> wall;
    KinematicHold holds;
    std::vector<double> reach;
  };
  std::vector<Held> walls;
  for (int wi = 0; wi < static_cast<int>(s.walls.size()); ++wi) {
    const KinematicHold holds = kinematic_hold(s, wi);
    if (holds.any) walls.push_back({s.walls[wi], holds, kinematic_reach(s, s.walls[wi])});
  }
  const NearTest<D> near_test(s);
  const Vec<D>* x = p.template get<Field::Position>().data();
  const int* body = p.template get<Field::BodyId>().data();
  Vec<D>* a = p.template get<Field::Acceleration>().data();
  return {n, streaming_parallel_min(), [=, walls = std::move(walls)](int begin, int end) {
            bool armed = false;
            for (const Held& held_by : walls) {
              const Wall<D>& w = held_by.wall;
              const KinematicHold& holds = held_by.holds;
              const double* r = held_by.reach.data();
              // It arms the next step's capture (on the positions this step ends with: the
              // drift comes after the capture).
              const bool near = near_test.any(w, holds, r, begin, end);
              armed = armed || near;
              if (!near) continue;
              for (int j = begin; j < end; ++j) {
                const double an = a[j].dot(w.normal);
                if (an < 0.0 && holds(j) && held((x[j] - w.point).dot(w.normal), r[body[j]])) a[j] -= an * w.normal;
              }
            }
            return armed ? -1.0 : std::numeric_limits<double>::infinity();
          }};
}

template <int D>
void arm_kinematic_capture(MechanicsState<D>& s, double least) {
  s.kinematic_capture_armed = least < 0.0;
}

template <int D>
void kinematic_wall_reactions(MechanicsState<D>& s) {
  arm_kinematic_capture(s, sweep_least(kinematic_reaction_sweep(s)));
}

template <int D>
void account_wall_work(MechanicsState<D>& s) {
  // Ghost walls: their power, summed over the step. Repulsive walls are conservative:
  // their work is minus the change of the energy they store, exactly (a power integral
  // with v^{n+1/2} would leave the leapfrog's first-order error of a stiff force).
  const auto& power = s.particles.template get<Field::WallPower>();
  double total = 0.0;
  for (int j = 0; j < s.particles.real_count(); ++j) total += power[j];
  const double stored = repulsive_wall_energy(s);
  s.energy.wall_work += s.dt * total - (stored - s.energy.repulsive_wall_energy);
  s.energy.repulsive_wall_energy = stored;
}

#define THERMOSPH_INSTANTIATE(D)                                           \
  template void refresh_ghosts<D>(MechanicsState<D>&);                     \
  template void update_neighbours<D>(MechanicsState<D>&);                  \
  template void build_ghosts_and_list<D>(MechanicsState<D>&);              \
  template void restore_neighbours<D>(MechanicsState<D>&);                 \
  template void repulsive_walls<D>(MechanicsState<D>&);                    \
  template double repulsive_wall_energy<D>(const MechanicsState<D>&);      \
  template double default_repulsive_strength<D>(const MechanicsState<D>&); \
  template void kinematic_wall_capture<D>(MechanicsState<D>&);             \
  template void kinematic_wall_reactions<D>(MechanicsState<D>&);           \
  template RowSweep kinematic_reaction_sweep<D>(MechanicsState<D>&);       \
  template void arm_kinematic_capture<D>(MechanicsState<D>&, double);      \
  template void account_wall_work<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
