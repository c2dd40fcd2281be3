#pragma once
// A parsed scene: plain data, validated, with the source line of every block so
// later checks (overlapping bodies, probes) can still point at the file.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <type_traits>
#include <vector>

#include "mechanics/material.hpp"
#include "mechanics/options.hpp"
#include "thermal/conduction_problem.hpp"
#include "thermal/heat_integrator.hpp"
#include "thermal/thermal_material.hpp"

namespace thermosph {

/// A body of particles on a regular lattice (cell centres). Vectors have three
/// components; a 2D scene uses the first two (cells[2] = 1).
///  - Box: the lattice fills [min, min + size] with cells[d] points per axis (a 2D
///    box may keep only an annulus about its centre).
///  - Cylinder (3D): a cubic-cell lattice in the cylinder's own frame (e1, e2 across,
///    the axis along: cells = {across the outer diameter, the same, along}); the body
///    keeps the points whose distance from the axis is in [inner_radius, radius].
///    Each particle carries its cell's volume, so the round surface is a staircase of
///    cells whose kept volume differs from pi R^2 L by the points' count (the scene
///    builder reports the ratio); min and size are its bounding box.
///  - Sphere (3D): the cubic lattice of its bounding box (cells = points across the
///    diameter), the points within `radius` of `base` (its centre) kept, as above.
struct BodySpec {
  enum class Shape { Box, Cylinder, Sphere };
  std::string name;
  int material = 0;  ///< index into Scene::materials
  Shape shape = Shape::Box;
  std::array<double, 3> min{};        ///< lower corner (cylinder: of its bounding box), m
  std::array<double, 3> size{};       ///< extent (cylinder: of its bounding box), m
  std::array<int, 3> cells{1, 1, 1};  ///< lattice points per axis (cylinder: e1, e2, axis)
  std::array<double, 3> velocity{};   ///< initial velocity, m/s
  double temperature = 293.15;        ///< initial temperature, K
  int line = 0;                       ///< where [[body]] starts
  /// Annulus [r_in, r_out] about the box centre (2D, m): only the lattice points with
  /// r_in <= |x - centre| <= r_out are particles. {0, 0}: the whole box.
  std::array<double, 2> annulus{};
  // Cylinder: the centre of its first end face, the unit axis, length and radii.
  std::array<double, 3> base{}, axis{0.0, 0.0, 1.0};
  double length = 0.0, radius = 0.0, inner_radius = 0.0;
  /// Symmetry planes that cut the body (the reader adds one for each symmetry wall the
  /// body's lattice crosses): only the lattice points on a plane's normal side are kept;
  /// the mirror ghosts of that wall stand in for the rest.
  struct Cut {
    std::array<double, 3> point{}, normal{};  ///< normal unit, into the kept part
  };
  std::vector<Cut> cuts;

  bool is_annulus() const { return annulus[1] > 0.0; }
  using Frame = std::array<std::array<double, 3>, 2>;
  /// The cylinder's frame: e1, e2 across (right-handed with the axis), deterministic.
  Frame cross_axes() const {
    const auto& a = axis;
    // e1 = a x z (a x x when a is along z), normalised; e2 = a x e1.
    const bool along_z = std::abs(a[2]) > 0.9;
    std::array<double, 3> e1 = along_z ? std::array<double, 3>{0.0, a[2], -a[1]}   // a x x
                                       : std::array<double, 3>{a[1], -a[0], 0.0};  // a x z
    const double n = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (double& c : e1) c /= n;
    const std::array<double, 3> e2{a[1] * e1[2] - a[2] * e1[1], a[2] * e1[0] - a[0] * e1[2],
                                   a[0] * e1[1] - a[1] * e1[0]};
    return {e1, e2};
  }
  /// Lattice spacing per lattice axis (box: x, y, z; cylinder: e1, e2, axis), m.
  std::array<double, 3> spacing() const {
    if (shape == Shape::Cylinder) return {2.0 * radius / cells[0], 2.0 * radius / cells[1], length / cells[2]};
    return {size[0] / cells[0], size[1] / cells[1], cells[2] > 0 ? size[2] / cells[2] : 0.0};
  }
  /// The lattice point (ix, iy, iz) at cell centres.
  std::array<double, 3> lattice_point(int ix, int iy, int iz = 0) const {
    return lattice_point(ix, iy, iz, spacing(), shape == Shape::Cylinder ? cross_axes() : Frame{});
  }
  /// Visit the lattice points the body keeps, in lattice order (x fastest): f(point),
  /// or f(point, {ix, iy, iz}), returns false to stop. The spacing and the cylinder's
  /// frame are taken once.
  template <class F>
  void for_each_kept_point(F&& f) const {
    const auto d = spacing();
    const Frame frame = shape == Shape::Cylinder ? cross_axes() : Frame{};
    for (int iz = 0; iz < cells[2]; ++iz)
      for (int iy = 0; iy < cells[1]; ++iy)
        for (int ix = 0; ix < cells[0]; ++ix) {
          const auto x = lattice_point(ix, iy, iz, d, frame);
          if (!keeps(x)) continue;
          bool more;
          if constexpr (std::is_invocable_v<F&, const std::array<double, 3>&, const std::array<int, 3>&>)
            more = f(x, std::array<int, 3>{ix, iy, iz});
          else
            more = f(x);
          if (!more) return;
        }
  }
  /// One lattice cell's volume: dx dy (2D, per unit depth), dx dy dz (3D), m^dimension.
  double cell_volume(int dimension) const {
    const auto d = spacing();
    double cell = 1.0;
    for (int k = 0; k < dimension; ++k) cell *= d[k];
    return cell;
  }
  /// Whether the body keeps lattice point x.
  bool keeps(const std::array<double, 3>& x) const {
    for (const Cut& c : cuts)
      if (!((x[0] - c.point[0]) * c.normal[0] + (x[1] - c.point[1]) * c.normal[1] + (x[2] - c.point[2]) * c.normal[2] >
            0.0))
        return false;
    if (shape == Shape::Sphere) return distance_from_centre(x) <= radius;
    if (shape == Shape::Cylinder) {
      const double r = distance_from_axis(x);
      return r >= inner_radius && r <= radius;
    }
    if (!is_annulus()) return true;
    const double r = std::hypot(x[0] - (min[0] + 0.5 * size[0]), x[1] - (min[1] + 0.5 * size[1]));
    return r >= annulus[0] && r <= annulus[1];
  }
  /// Cylinder: distance of x from the axis line, m.
  double distance_from_axis(const std::array<double, 3>& x) const {
    const std::array<double, 3> d{x[0] - base[0], x[1] - base[1], x[2] - base[2]};
    const double w = d[0] * axis[0] + d[1] * axis[1] + d[2] * axis[2];
    return std::sqrt(std::max(0.0, d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - w * w));
  }
  /// Sphere: distance of x from its centre, m.
  double distance_from_centre(const std::array<double, 3>& x) const {
    return std::sqrt((x[0] - base[0]) * (x[0] - base[0]) + (x[1] - base[1]) * (x[1] - base[1]) +
                     (x[2] - base[2]) * (x[2] - base[2]));
  }
  /// Whether x lies inside the body's region (shrunk by `margin` m): overlap checks.
  bool contains(const std::array<double, 3>& x, int dimension, double margin) const {
    if (shape == Shape::Sphere) return distance_from_centre(x) < radius - margin;
    if (shape == Shape::Cylinder) {
      const double w = (x[0] - base[0]) * axis[0] + (x[1] - base[1]) * axis[1] + (x[2] - base[2]) * axis[2];
      const double r = distance_from_axis(x);
      return w > margin && w < length - margin && r < radius - margin && r > inner_radius + margin;
    }
    for (int d = 0; d < dimension; ++d)
      if (!(x[d] > min[d] + margin && x[d] < min[d] + size[d] - margin)) return false;
    return true;
  }
  /// The exact shape's volume (2D: area per unit depth), m^3; a cut body's kept part
  /// (each cut is one of its symmetry planes, perpendicular to the others: half each).
  double exact_volume(int dimension) const { return whole_volume(dimension) / static_cast<double>(1 << cuts.size()); }
  double whole_volume(int dimension) const {
    constexpr double pi = std::numbers::pi;
    if (shape == Shape::Sphere) return 4.0 / 3.0 * pi * radius * radius * radius;
    if (shape == Shape::Cylinder) return pi * (radius * radius - inner_radius * inner_radius) * length;
    if (is_annulus()) return pi * (annulus[1] * annulus[1] - annulus[0] * annulus[0]);
    double v = 1.0;
    for (int d = 0; d < dimension; ++d) v *= size[d];
    return v;
  }
  /// `particles` cells' volume over exact_volume: 1 for a box; the staircase of a round
  /// body's lattice.
  double volume_ratio(std::int64_t particles, int dimension) const {
    return static_cast<double>(particles) * cell_volume(dimension) / exact_volume(dimension);
  }
  /// Lattice points before the keep test (an upper bound on the particles).
  std::int64_t lattice_count() const { return static_cast<std::int64_t>(cells[0]) * cells[1] * cells[2]; }
  /// Particles the body makes: the lattice points it keeps (a box keeps them all).
  std::int64_t particle_count() const {
    if (shape == Shape::Box && !is_annulus() && cuts.empty()) return lattice_count();
    std::int64_t kept = 0;
    for_each_kept_point([&](const std::array<double, 3>&) { return ++kept, true; });
    return kept;
  }

  /// The lattice's axes in the scene's frame: x, y, z (box, sphere); e1, e2, axis (cylinder).
  std::array<std::array<double, 3>, 3> lattice_axes() const {
    if (shape != Shape::Cylinder) return {{{1.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {0.0, 0.0, 1.0}}};
    const auto [e1, e2] = cross_axes();
    return {e1, e2, axis};
  }
  /// Whether lattice cell (ix, iy, iz) exists and the body keeps its point (false
  /// outside the lattice): the outline of a body is where a kept cell meets one that is not.
  bool keeps_cell(int ix, int iy, int iz, const std::array<double, 3>& d, const Frame& frame) const {
    if (ix < 0 || iy < 0 || iz < 0 || ix >= cells[0] || iy >= cells[1] || iz >= cells[2]) return false;
    return keeps(lattice_point(ix, iy, iz, d, frame));
  }
  /// lattice_point(ix, iy, iz) with the spacing and the cylinder's frame given.
  std::array<double, 3> lattice_point(int ix, int iy, int iz, const std::array<double, 3>& d,
                                      const Frame& frame) const {
    if (shape == Shape::Cylinder) {
      const auto& [e1, e2] = frame;
      const double u = (ix + 0.5) * d[0] - radius, v = (iy + 0.5) * d[1] - radius, w = (iz + 0.5) * d[2];
      return {base[0] + u * e1[0] + v * e2[0] + w * axis[0], base[1] + u * e1[1] + v * e2[1] + w * axis[1],
              base[2] + u * e1[2] + v * e2[2] + w * axis[2]};
    }
    return {min[0] + (ix + 0.5) * d[0], min[1] + (iy + 0.5) * d[1], min[2] + (iz + 0.5) * d[2]};
  }
};

/// Which physics a scene runs (only its steps are assembled).
enum class Physics {
  Mechanics,        ///< explicit SPH solid mechanics, isothermal (no thermal object at all)
  Thermal,          ///< heat conduction on fixed particles
  ThermoMechanical  ///< both on one particle store: plastic work heats, heat softens
};

/// Whether a coupled scene conducts heat: `Auto` skips conduction when the
/// diffusion length over the scene's time is far below one particle spacing.
enum class ConductionMode { Auto, On, Off };

/// One phase of a coupled run. A mechanics phase steps the explicit solver (with
/// conduction on its own clock); a cooling phase (`mechanics = false`) freezes the
/// particles where they are and integrates only conduction and convection with
/// CVODE's own step sizes.
struct PhaseSpec {
  std::string name;
  double end_time = 0.0;          ///< absolute time at which the phase ends, s
  bool mechanics = true;          ///< false: a cooling phase
  double kinetic_fraction = 0.0;  ///< mechanics phase: end early once kinetic energy < this x its initial value
  double output_interval = 0.0;   ///< snapshot interval in this phase, s (0: the scene's output.interval)
  int line = 0;
};

/// [coupling]: the schedule between the explicit and the implicit clocks.
struct CouplingSpec {
  double interval = 0.0;  ///< conduction (coupling) interval, s; 0: 0.1 dx^2/alpha_max, at most phase/20
  ConductionMode conduction = ConductionMode::Auto;
  double skip_ratio = 0.1;        ///< Auto: skip when sqrt(alpha_max t_end) < this x dx_min
  bool viscous_heating = true;    ///< artificial-viscosity dissipation heats the material
  std::vector<PhaseSpec> phases;  ///< empty: one mechanics phase to scene.end_time
};

/// Initial temperature inside a circle (3D: a sphere), applied after the bodies' values.
struct TemperatureRegion {
  std::array<double, 3> center{};  ///< m
  double radius = 0.0;             ///< m
  double temperature = 0.0;        ///< K
};

/// A thermal boundary condition.
struct ThermalBcSpec {
  enum class Kind { Dirichlet, Insulated, Convection, Flux, Fixed } kind = Kind::Dirichlet;
  std::array<double, 3> point{}, normal{};     ///< mirror walls (dirichlet, insulated)
  std::array<double, 3> box_min{}, box_max{};  ///< region (convection, flux: on detected surface particles; fixed)
  bool has_box = false;
  double temperature = 0.0;  ///< K (dirichlet, fixed)
  double h = 0.0;            ///< W/m^2/K (convection)
  double t_inf = 0.0;        ///< K (convection)
  double flux = 0.0;         ///< W/m^2 into the body (flux)
  int line = 0;
};

struct ThermalSpec {
  HeatSolverOptions solver;   ///< never Auto after parsing: resolved for this scene
  std::string solver_reason;  ///< why this solver (the plan prints it)
  ConductivityMean mean = ConductivityMean::Harmonic;
  double eta = 0.1;
  bool normalise = true;
};

/// A tracked particle: the one of `body` nearest `position` at t = 0.
struct ProbeSpec {
  std::string name;
  int body = 0;
  std::array<double, 3> position{};  ///< m
  int line = 0;
};

struct OutputSpec {
  double interval = 0.0;          ///< VTK snapshot interval, s (0: 20 snapshots)
  double history_interval = 0.0;  ///< history.csv / energy.csv interval, s (0: every 10 steps)
  bool vtk = true;
  int revolved_copies = 0;           ///< axisymmetric: also a revolved 3D view, this many points per ring (0: none)
  double checkpoint_interval = 0.0;  ///< s of simulated time between checkpoints (0: only when stopped early)
};

struct Scene {
  std::string file;
  std::string name;
  std::string description;
  int dimension = 2;  ///< 2: plane strain or axisymmetric (r, z); 3: scene.geometry = "3d"
  /// A 3D scene written in (r, z), as an axisymmetric one, and revolved about the y axis
  /// by the reader (bodies from r = 0 become cylinders, walls planes normal to y).
  bool revolved = false;
  /// How much of a revolved scene is built (scene.revolve): the whole solid of
  /// revolution, the half z >= 0 or the quarter x, z >= 0, behind symmetry planes through
  /// its axis (the reader adds them as symmetry walls). Masses, energies and forces are
  /// then the modelled part's.
  enum class Revolve { Full, Half, Quarter } revolve = Revolve::Full;
  double end_time = 0.0;    ///< s
  double resolution = 1.0;  ///< multiplies every body's cells per axis
  long max_steps = 10'000'000;
  MechanicsOptions mechanics;
  Physics physics = Physics::Mechanics;
  std::vector<Material> materials;
  std::vector<ThermalMaterial> thermal_materials;  ///< parallel to materials
  std::vector<TemperatureRegion> temperature_regions;
  std::vector<ThermalBcSpec> thermal_bcs;
  ThermalSpec thermal;
  CouplingSpec coupling;
  std::vector<BodySpec> bodies;
  std::vector<Wall<3>> walls;  ///< 2D scenes: the first two components (z = 0)
  std::vector<ProbeSpec> probes;
  OutputSpec output;
};

/// Parse and validate a scene file. `overrides` are "dotted.key=value" strings
/// (from --set) applied before validation. Throws ConfigError (file, line, key,
/// value, accepted range) on any problem.
Scene load_scene(const std::string& path, const std::vector<std::string>& overrides = {});

/// Same, from TOML text (tests); `name` stands in for the file name in messages.
Scene parse_scene(const std::string& text, const std::string& name, const std::vector<std::string>& overrides = {});

}  // namespace thermosph
