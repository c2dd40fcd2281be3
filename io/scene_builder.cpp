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

double initial_temperature(const Scene& scene, int body, const Vec<2>& x) {
  double t = scene.bodies[body].temperature;
  for (const auto& reg : scene.temperature_regions)
    if ((x - Vec<2>(reg.center[0], reg.center[1])).norm() <= reg.radius) t = reg.temperature;
  return t;
}

void build_mechanics_state(const Scene& scene, MechanicsState<2>& s) {
  s.options = scene.mechanics;
  s.materials = scene.materials;
  s.walls = scene.walls;
  allocate_mechanics_fields(s);
  // A temperature field exists where something reads it: a coupled scene, or an
  // isothermal mechanics scene whose strength depends on temperature (held fixed).
  bool temperature_dependent = false;
  for (const auto& m : s.materials) temperature_dependent |= m.temperature_dependent_strength();
  if (scene.physics == Physics::ThermoMechanical)
    ThermalCoupling<2>::allocate_fields(s);
  else if (temperature_dependent) {
    s.particles.allocate(Field::Temperature);
    s.particles.allocate(Field::FlowStress);
  }
  std::int64_t count = 0;  // the parser refused more than 2e9
  for (const auto& b : scene.bodies) count += b.particle_count();
  const int total = static_cast<int>(count);
  s.particles.resize(total, 0);
  auto& p = s.particles;
  auto& x = p.get<Field::Position>();
  auto& x0 = p.get<Field::ReferencePosition>();
  auto& v = p.get<Field::Velocity>();
  auto& m = p.get<Field::Mass>();
  auto& rho = p.get<Field::Density>();
  auto& h = p.get<Field::SmoothingLength>();
  auto& body = p.get<Field::BodyId>();
  auto& id = p.get<Field::ParticleId>();
  // Axisymmetric: the ring of cross-section dr dz at radius r has mass rho0 2 pi r dr dz;
  // the planar passes see rho0 dr dz (mechanics/geometry.hpp).
  const bool axisymmetric = scene.mechanics.geometry == Geometry::Axisymmetric;
  std::vector<double>* ring = axisymmetric ? &p.get<Field::RingMass>() : nullptr;
  int j = 0;
  for (int b = 0; b < static_cast<int>(scene.bodies.size()); ++b) {
    const BodySpec& spec = scene.bodies[b];
    const Material& mat = scene.materials[spec.material];
    const double dx = spec.size[0] / spec.cells[0], dy = spec.size[1] / spec.cells[1];
    Body<2> body_info;
    body_info.name = spec.name;
    body_info.material = spec.material;
    body_info.initial_velocity = Vec<2>(spec.velocity[0], spec.velocity[1]);
    body_info.spacing = Vec<2>(dx, dy);
    body_info.particle_count = 0;
    s.bodies.push_back(body_info);
    for (int iy = 0; iy < spec.cells[1]; ++iy)
      for (int ix = 0; ix < spec.cells[0]; ++ix) {
        const auto point = spec.lattice_point(ix, iy);
        if (!spec.keeps(point)) continue;
        ++s.bodies.back().particle_count;
        x[j] = Vec<2>(point[0], point[1]);
        x0[j] = x[j];
        v[j] = body_info.initial_velocity;
        m[j] = mat.density * dx * dy;  // per unit depth (plane strain); planar (axisymmetric)
        if (ring) (*ring)[j] = mat.density * 2.0 * std::numbers::pi * point[0] * dx * dy;
        rho[j] = mat.density;
        h[j] = scene.mechanics.h_factor * std::sqrt(dx * dy);
        body[j] = b;
        id[j] = j;
        ++j;
      }
  }
  if (p.has(Field::Temperature)) {
    auto& t = p.get<Field::Temperature>();
    for (int i = 0; i < total; ++i) t[i] = initial_temperature(scene, body[i], x[i]);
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

std::vector<int> locate_probes(const Scene& scene, const MechanicsState<2>& s) {
  std::vector<int> ids;
  const auto& x = s.particles.get<Field::Position>();
  const auto& body = s.particles.get<Field::BodyId>();
  const auto& id = s.particles.get<Field::ParticleId>();
  for (const auto& probe : scene.probes) {
    const Vec<2> target(probe.position[0], probe.position[1]);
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

CouplingSchedule plan_coupling(const Scene& scene, const MechanicsState<2>& s) {
  CouplingSchedule c;
  double dx = 1e300;
  for (const auto& b : s.bodies) dx = std::min(dx, b.spacing.minCoeff());
  const double alpha = ThermalCoupling<2>::max_diffusivity(scene.thermal_materials, scene.materials);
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

std::vector<SurfaceExchange<2>> surface_exchange(const Scene& scene) {
  std::vector<SurfaceExchange<2>> out;
  for (const auto& bc : scene.thermal_bcs) {
    SurfaceExchange<2> x;
    x.convection = bc.kind == ThermalBcSpec::Kind::Convection;
    x.h = bc.h;
    x.t_inf = bc.t_inf;
    x.flux = bc.flux;
    x.box_min = Vec<2>(bc.box_min[0], bc.box_min[1]);
    x.box_max = Vec<2>(bc.box_max[0], bc.box_max[1]);
    out.push_back(x);
  }
  return out;
}

}  // namespace

std::unique_ptr<ThermalCoupling<2>> make_coupling(const Scene& scene, MechanicsState<2>& s,
                                                  const CouplingSchedule& schedule) {
  return std::make_unique<ThermalCoupling<2>>(s, scene.thermal_materials, surface_exchange(scene),
                                              coupling_options(scene, schedule.interval));
}

}  // namespace thermosph
