#pragma once
// A parsed scene: plain data, validated, with the source line of every block so
// later checks (overlapping bodies, probes) can still point at the file.
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "mechanics/material.hpp"
#include "mechanics/options.hpp"
#include "thermal/conduction_problem.hpp"
#include "thermal/heat_integrator.hpp"
#include "thermal/thermal_material.hpp"

namespace thermosph {

/// A rectangular block of particles on a regular lattice (cell centres).
struct BodySpec {
  std::string name;
  int material = 0;                  ///< index into Scene::materials
  std::array<double, 2> min{};       ///< lower-left corner, m
  std::array<double, 2> size{};      ///< extent, m
  std::array<int, 2> cells{};        ///< particles per axis at resolution 1
  std::array<double, 2> velocity{};  ///< initial velocity, m/s
  double temperature = 293.15;       ///< initial temperature, K
  int line = 0;                      ///< where [[body]] starts
  /// Annulus [r_in, r_out] about the box centre (m): only the lattice points with
  /// r_in <= |x - centre| <= r_out are particles. {0, 0}: the whole box.
  std::array<double, 2> annulus{};
  bool is_annulus() const { return annulus[1] > 0.0; }
  /// The lattice point (ix, iy) at cell centres, and whether the body keeps it.
  std::array<double, 2> lattice_point(int ix, int iy) const {
    return {min[0] + (ix + 0.5) * size[0] / cells[0], min[1] + (iy + 0.5) * size[1] / cells[1]};
  }
  bool keeps(const std::array<double, 2>& x) const {
    if (!is_annulus()) return true;
    const double r = std::hypot(x[0] - (min[0] + 0.5 * size[0]), x[1] - (min[1] + 0.5 * size[1]));
    return r >= annulus[0] && r <= annulus[1];
  }
  /// Particles the body makes: the lattice points it keeps (a box keeps them all).
  std::int64_t particle_count() const {
    if (!is_annulus()) return static_cast<std::int64_t>(cells[0]) * cells[1];
    std::int64_t kept = 0;
    for (int iy = 0; iy < cells[1]; ++iy)
      for (int ix = 0; ix < cells[0]; ++ix) kept += keeps(lattice_point(ix, iy));
    return kept;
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

/// Initial temperature inside a circle (applied after the bodies' uniform values).
struct TemperatureRegion {
  std::array<double, 2> center{};  ///< m
  double radius = 0.0;             ///< m
  double temperature = 0.0;        ///< K
};

/// A thermal boundary condition.
struct ThermalBcSpec {
  enum class Kind { Dirichlet, Insulated, Convection, Flux, Fixed } kind = Kind::Dirichlet;
  std::array<double, 2> point{}, normal{};     ///< mirror walls (dirichlet, insulated)
  std::array<double, 2> box_min{}, box_max{};  ///< region (convection, flux: on detected surface particles; fixed)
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
  std::array<double, 2> position{};  ///< m
  int line = 0;
};

struct OutputSpec {
  double interval = 0.0;          ///< VTK snapshot interval, s (0: 20 snapshots)
  double history_interval = 0.0;  ///< history.csv / energy.csv interval, s (0: every 10 steps)
  bool vtk = true;
  double checkpoint_interval = 0.0;  ///< s of simulated time between checkpoints (0: only when stopped early)
};

struct Scene {
  std::string file;
  std::string name;
  std::string description;
  int dimension = 2;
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
  std::vector<Wall<2>> walls;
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
