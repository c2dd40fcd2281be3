#include "io/scene_builder.hpp"

#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <sstream>

#include "coupling/thermal_coupling.hpp"
#include "mechanics/plan.hpp"
#include "sph/errors.hpp"

namespace thermosph {

template <int D>
double initial_temperature(const Scene& scene, int body, const Vec<D>& x) {
  double t = scene.bodies[body].temperature;
  for (const auto& reg : scene.temperature_regions) {
    Vec<D> c;
    for (int d = 0; d < D; ++d) c[d] = reg.center[d];
    if ((x - c).norm() <= reg.radius) t = reg.temperature;
  }
  return t;
}

template <int D>
std::vector<Wall<D>> scene_walls(const Scene& scene) {
  std::vector<Wall<D>> out;
  for (const Wall<3>& w : scene.walls) {
    Wall<D> v;
    v.name = w.name;
    v.kind = w.kind;
    v.symmetry = w.symmetry;
    v.local_release = w.local_release;
    v.slip = w.slip;
    v.strength = w.strength;
    v.range = w.range;
    v.point = w.point.template head<D>();
    v.normal = w.normal.template head<D>();
    out.push_back(v);
  }
  return out;
}

template <int D>
void build_mechanics_state(const Scene& scene, MechanicsState<D>& s) {
  if (scene.dimension != D)
    throw ConfigError(
        "scene.geometry", "",
        "a " + std::to_string(scene.dimension) + "D scene built as " + std::to_string(D) + "D (internal error)",
        scene.file, 0);
  s.options = scene.mechanics;
  s.materials = scene.materials;
  s.walls = scene_walls<D>(scene);
  allocate_mechanics_fields(s);
  // A temperature field exists where something reads it: a coupled scene, or an
  // isothermal mechanics scene whose strength depends on temperature (held fixed).
  bool temperature_dependent = false;
  for (const auto& m : s.materials) temperature_dependent |= m.temperature_dependent_strength();
  if (scene.physics == Physics::ThermoMechanical)
    ThermalCoupling<D>::allocate_fields(s);
  else if (temperature_dependent) {
    s.particles.allocate(Field::Temperature);
    s.particles.allocate(Field::FlowStress);
  }
  std::int64_t count = 0;  // the parser refused more than 2e9
  for (const auto& b : scene.bodies) count += b.particle_count();
  const int total = static_cast<int>(count);
  s.particles.resize(total, 0);
  auto& p = s.particles;
  auto& x = p.template get<Field::Position>();
  auto& x0 = p.template get<Field::ReferencePosition>();
  auto& v = p.template get<Field::Velocity>();
  auto& m = p.template get<Field::Mass>();
  auto& rho = p.template get<Field::Density>();
  auto& h = p.template get<Field::SmoothingLength>();
  auto& body = p.template get<Field::BodyId>();
  auto& id = p.template get<Field::ParticleId>();
  // Axisymmetric: the ring of cross-section dr dz at radius r has mass rho0 2 pi r dr dz;
  // the planar passes see rho0 dr dz (mechanics/geometry.hpp).
  const bool axisymmetric = scene.mechanics.geometry == Geometry::Axisymmetric;
  std::vector<double>* ring = axisymmetric ? &p.template get<Field::RingMass>() : nullptr;
  int j = 0;
  for (int b = 0; b < static_cast<int>(scene.bodies.size()); ++b) {
    const BodySpec& spec = scene.bodies[b];
    const Material& mat = scene.materials[spec.material];
    const auto d = spec.spacing();
    // The cell: dx dy per unit depth (plane strain; planar, axisymmetric), dx dy dz in 3D.
    const double cell = spec.cell_volume(D);
    const double h_cell = lattice_smoothing_length(scene.mechanics.h_factor, cell, D);
    Body<D> body_info;
    body_info.name = spec.name;
    body_info.material = spec.material;
    for (int k = 0; k < D; ++k) body_info.initial_velocity[k] = spec.velocity[k];
    // Spacing along the global axes: a box's, or an axis-aligned cylinder's (across, along);
    // an oblique cylinder's smaller one on every axis.
    if (spec.shape == BodySpec::Shape::Cylinder) {
      const double across = d[0], along = d[2], lo = std::min(across, along);
      for (int k = 0; k < D; ++k)
        body_info.spacing[k] = std::abs(std::abs(spec.axis[k]) - 1.0) < 1e-12 ? along
                               : std::abs(spec.axis[k]) < 1e-12               ? across
                                                                              : lo;
    } else {
      for (int k = 0; k < D; ++k) body_info.spacing[k] = d[k];
    }
    body_info.particle_count = 0;
    s.bodies.push_back(body_info);
    spec.for_each_kept_point([&](const std::array<double, 3>& point) {
      ++s.bodies.back().particle_count;
      for (int k = 0; k < D; ++k) x[j][k] = point[k];
      x0[j] = x[j];
      v[j] = body_info.initial_velocity;
      m[j] = mat.density * cell;
      if (ring) (*ring)[j] = mat.density * 2.0 * std::numbers::pi * point[0] * cell;
      rho[j] = mat.density;
      h[j] = h_cell;
      body[j] = b;
      id[j] = j;
      ++j;
      return true;
    });
  }
  if (p.has(Field::Temperature)) {
    auto& t = p.template get<Field::Temperature>();
    for (int i = 0; i < total; ++i) t[i] = initial_temperature<D>(scene, body[i], x[i]);
  }
  s.index_of_id.resize(total);
  for (int i = 0; i < total; ++i) s.index_of_id[i] = i;
  // Walls: no particle may start inside a wall's solid half-space.
  for (int w = 0; w < static_cast<int>(s.walls.size()); ++w)
    for (int i = 0; i < total; ++i)
      if ((x[i] - s.walls[w].point).dot(s.walls[w].normal) <= 0.0)
        throw ConfigError("wall." + std::to_string(w) + ".point", "",
                          "body '" + s.bodies[body[i]].name + "' starts inside wall '" + s.walls[w].name +
                              "': particle centres must lie on the normal's side",
                          scene.file, 0);
}

template <int D>
std::vector<int> locate_probes(const Scene& scene, const MechanicsState<D>& s) {
  std::vector<int> ids;
  const auto& x = s.particles.template get<Field::Position>();
  const auto& body = s.particles.template get<Field::BodyId>();
  const auto& id = s.particles.template get<Field::ParticleId>();
  for (const auto& probe : scene.probes) {
    Vec<D> target;
    for (int d = 0; d < D; ++d) target[d] = probe.position[d];
    int best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (int j = 0; j < s.particles.real_count(); ++j)
      if (body[j] == probe.body && (x[j] - target).norm() < best_d) {
        best_d = (x[j] - target).norm();
        best = j;
      }
    if (best < 0)
      throw ConfigError("probe.position", "", "no particle of body '" + s.bodies[probe.body].name + "' to track",
                        scene.file, probe.line);
    ids.push_back(id[best]);
  }
  return ids;
}

template <int D>
CouplingSchedule plan_coupling(const Scene& scene, const MechanicsState<D>& s) {
  CouplingSchedule c;
  double dx = 1e300;
  for (const auto& b : s.bodies) dx = std::min(dx, b.spacing.minCoeff());
  const double alpha = ThermalCoupling<D>::max_diffusivity(scene.thermal_materials, scene.materials);
  const double diffusion_time = dx * dx / alpha;  // across one particle spacing
  const auto& phases = scene.coupling.phases;
  double first_mechanics = scene.end_time;
  {
    double t0 = 0.0;
    for (const auto& ph : phases) {
      if (ph.mechanics) {
        first_mechanics = ph.end_time - t0;
        break;
      }
      t0 = ph.end_time;
    }
  }
  std::ostringstream why;
  if (scene.coupling.interval > 0.0) {
    c.interval = scene.coupling.interval;
    why << "set by coupling.interval";
  } else {
    c.interval = std::min(0.1 * diffusion_time, first_mechanics / 20.0);
    why << "default min(0.1 dx^2/alpha = " << 0.1 * diffusion_time << " s, impact phase/20 = " << first_mechanics / 20.0
        << " s), dx = " << dx << " m, alpha = " << alpha << " m^2/s";
  }
  c.interval_reason = why.str();
  double t0 = 0.0;
  for (const auto& ph : phases) {
    std::ostringstream r;
    bool on = true;
    if (!ph.mechanics) {
      r << "cooling phase: particles frozen, conduction + surface exchange only";
    } else if (scene.coupling.conduction == ConductionMode::Off) {
      on = false;
      r << "adiabatic (coupling.conduction = \"off\")";
    } else {
      const double length = std::sqrt(alpha * (ph.end_time - t0));
      const double ratio = length / dx;
      if (scene.coupling.conduction == ConductionMode::Auto && ratio < scene.coupling.skip_ratio) {
        on = false;
        r << "adiabatic: diffusion length sqrt(alpha t) = " << length << " m = " << ratio
          << " dx < coupling.skip_ratio = " << scene.coupling.skip_ratio << " (conduction = \"on\" forces it)";
      } else {
        r << "conduction every " << c.interval << " s (diffusion length over the phase = " << ratio << " dx)";
      }
    }
    c.conduct.push_back(on);
    c.reason.push_back(r.str());
    t0 = ph.end_time;
  }
  return c;
}

namespace {

CouplingOptions coupling_options(const Scene& scene, double interval) {
  CouplingOptions o;
  o.interval = interval;
  o.viscous_heating = scene.coupling.viscous_heating;
  o.solver = scene.thermal.solver;
  o.mean = scene.thermal.mean;
  o.eta = scene.thermal.eta;
  o.normalise = scene.thermal.normalise;
  return o;
}

template <int D>
std::vector<SurfaceExchange<D>> surface_exchange(const Scene& scene) {
  std::vector<SurfaceExchange<D>> out;
  for (const auto& bc : scene.thermal_bcs) {
    SurfaceExchange<D> x;
    x.convection = bc.kind == ThermalBcSpec::Kind::Convection;
    x.h = bc.h;
    x.t_inf = bc.t_inf;
    x.flux = bc.flux;
    for (int d = 0; d < D; ++d) {
      x.box_min[d] = bc.box_min[d];
      x.box_max[d] = bc.box_max[d];
    }
    out.push_back(x);
  }
  return out;
}

}  // namespace

template <int D>
std::unique_ptr<ThermalCoupling<D>> make_coupling(const Scene& scene, MechanicsState<D>& s,
                                                  const CouplingSchedule& schedule) {
  return std::make_unique<ThermalCoupling<D>>(s, scene.thermal_materials, surface_exchange<D>(scene),
                                              coupling_options(scene, schedule.interval));
}

#define THERMOSPH_INSTANTIATE(D)                                                                  \
  template double initial_temperature<D>(const Scene&, int, const Vec<D>&);                       \
  template std::vector<Wall<D>> scene_walls<D>(const Scene&);                                     \
  template void build_mechanics_state<D>(const Scene&, MechanicsState<D>&);                       \
  template std::vector<int> locate_probes<D>(const Scene&, const MechanicsState<D>&);             \
  template CouplingSchedule plan_coupling<D>(const Scene&, const MechanicsState<D>&);             \
  template std::unique_ptr<ThermalCoupling<D>> make_coupling<D>(const Scene&, MechanicsState<D>&, \
                                                                const CouplingSchedule&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
