// Turns a parsed thermal scene into its conduction problem: particles fixed on each
// body's lattice, mirror walls, and the surface conditions on the bodies' outlines.
#include <cmath>

#include "io/scene_builder.hpp"
#include "sph/errors.hpp"

namespace thermosph {

namespace {

/// A lattice cell's face on a body's outline (its neighbour cell is not in the body):
/// where convection and flux conditions act.
template <int D>
struct OutlineFace {
  int particle = 0;
  Vec<D> centre, outward;
  double area = 0.0;  ///< m^(D-1) (2D: per unit depth; axisymmetric: the planar length x r_face / r)
};

}  // namespace

template <int D>
void build_conduction_problem(const Scene& scene, ConductionProblem<D>& p, std::vector<double>& temperature,
                              std::vector<int>& body_of) {
  using Kind = ThermalBcSpec::Kind;
  if (scene.dimension != D)
    throw ConfigError(
        "scene.geometry", "",
        "a " + std::to_string(scene.dimension) + "D thermal scene built as " + std::to_string(D) + "D (internal error)",
        scene.file, 0);
  const bool axisymmetric = scene.mechanics.geometry == Geometry::Axisymmetric;
  p.axisymmetric = axisymmetric;
  // Mirror walls first: they decide which outline faces are closed. (The reader adds
  // an axisymmetric scene's axis as an insulated wall.)
  for (const auto& bc : scene.thermal_bcs) {
    if (bc.kind != Kind::Dirichlet && bc.kind != Kind::Insulated) continue;
    ThermalWall<D> w;
    w.point = head_of<D>(bc.point);
    w.normal = head_of<D>(bc.normal).normalized();
    w.temperature = bc.temperature;
    w.insulated = bc.kind == Kind::Insulated;
    p.walls.push_back(w);
  }
  // The symmetry planes the reader adds (a revolved half or quarter; the axis, which is
  // already a thermal mirror above) are insulated mirrors: no heat crosses a plane of
  // symmetry.
  for (const auto& sw : scene.walls) {
    if (!sw.symmetry) continue;
    const Vec<D> point = sw.point.template head<D>(), normal = sw.normal.template head<D>();
    bool held = false;
    for (const auto& w : p.walls)
      held |= w.normal.dot(normal) > 1.0 - 1e-12 && std::abs((w.point - point).dot(normal)) <= 1e-12;
    if (held) continue;
    ThermalWall<D> w;
    w.point = point;
    w.normal = normal;
    w.insulated = true;
    p.walls.push_back(w);
  }
  // Particles: every lattice point a body keeps (boxes, annuli, cylinders, spheres),
  // each with its cell's volume; the outline faces where a kept cell meets one that
  // is not. A round body's outline is a staircase whose face area exceeds the surface's
  // (4/pi for a circle, at any resolution), so each face counts with the projection
  // |n . e| of the exact surface's normal n on its own direction e: over the faces that
  // cover a surface element dS, sum A_face |n . e| = sum_a n_a^2 dS = dS.
  std::vector<OutlineFace<D>> faces;
  for (int b = 0; b < static_cast<int>(scene.bodies.size()); ++b) {
    const BodySpec& spec = scene.bodies[b];
    const Material& mat = scene.materials[spec.material];
    const ThermalMaterial& tm = scene.thermal_materials[spec.material];
    const auto d = spec.spacing();
    const auto frame = spec.shape == BodySpec::Shape::Cylinder ? spec.cross_axes() : BodySpec::Frame{};
    const auto axes = spec.lattice_axes();
    const double cell = spec.cell_volume(D);  // per unit depth in 2D (axisymmetric: the ring's cross-section)
    const double h = lattice_smoothing_length(scene.mechanics.h_factor, cell, D);
    // |n . e| at a face centre c with direction e along lattice axis a (1 on flat faces).
    auto projection = [&](const Vec<D>& c, const Vec<D>& e, int a) {
      Vec<D> n = Vec<D>::Zero();
      if (spec.shape == BodySpec::Shape::Cylinder) {
        if (a == 2) return 1.0;  // an end face
        Vec<D> along;
        for (int k = 0; k < D; ++k) n[k] = c[k] - spec.base[k], along[k] = spec.axis[k];
        n -= n.dot(along) * along;  // radial, from the axis (a tube's bore: the sign does not matter)
      } else if (spec.shape == BodySpec::Shape::Sphere) {
        for (int k = 0; k < D; ++k) n[k] = c[k] - spec.base[k];
      } else if (spec.is_annulus()) {
        for (int k = 0; k < D; ++k) {
          const double lo = spec.min[k], hi = spec.min[k] + spec.size[k];
          if (std::abs(c[k] - lo) < 1e-9 * spec.size[k] || std::abs(c[k] - hi) < 1e-9 * spec.size[k])
            return 1.0;  // on the box that clips the ring
          n[k] = c[k] - (lo + 0.5 * spec.size[k]);
        }
      } else {
        return 1.0;
      }
      const double norm = n.norm();
      return norm > 0.0 ? std::abs(n.dot(e)) / norm : 1.0;
    };
    spec.for_each_kept_point([&](const std::array<double, 3>& point, const std::array<int, 3>& index) {
      const Vec<D> x = head_of<D>(point);
      const int j = static_cast<int>(p.position.size());
      p.position.push_back(x);
      p.mass.push_back(mat.density * cell);  // planar when axisymmetric: the ring's is 2 pi r times it
      p.density.push_back(mat.density);
      p.smoothing_length.push_back(h);
      p.conductivity.push_back(tm.conductivity);
      p.specific_heat.push_back(tm.specific_heat);
      p.material.push_back(spec.material);
      temperature.push_back(initial_temperature(scene, b, x));
      body_of.push_back(b);
      for (int a = 0; a < D; ++a)
        for (int side : {-1, 1}) {
          std::array<int, 3> next = index;
          next[a] += side;
          if (spec.keeps_cell(next[0], next[1], next[2], d, frame)) continue;
          OutlineFace<D> f;
          f.particle = j;
          for (int k = 0; k < D; ++k) {
            f.outward[k] = side * axes[a][k];
            f.centre[k] = x[k] + 0.5 * d[a] * f.outward[k];
          }
          f.area = projection(f.centre, f.outward, a);
          for (int k = 0; k < D; ++k)
            if (k != a) f.area *= d[k];
          // The ring's face has area 2 pi r_face x (its length): relative to the
          // particle's 2 pi r, that is r_face / r (faces normal to z: 1).
          if (axisymmetric) f.area *= f.centre[0] / x[0];
          faces.push_back(f);
        }
      return true;
    });
  }
  for (const auto& m : scene.thermal_materials) p.dependence.push_back(m.dependence);
  p.kernel = scene.mechanics.kernel;
  p.mean = scene.thermal.mean;
  p.eta_factor = scene.thermal.eta;
  p.normalise = scene.thermal.normalise;
  const int n = static_cast<int>(p.position.size());
  p.boundary.resize(n);
  // An outline face is free unless it lies on a mirror wall's plane facing it.
  auto covered = [&](const OutlineFace<D>& f) {
    for (const auto& w : p.walls)
      if (std::abs((f.centre - w.point).dot(w.normal)) < 1e-9 * (1.0 + f.centre.norm()) &&
          f.outward.dot(w.normal) < -0.99)
        return true;
    return false;
  };
  auto in_box = [](const ThermalBcSpec& bc, const Vec<D>& x) {
    for (int k = 0; k < D; ++k)
      if (!(x[k] >= bc.box_min[k] && x[k] <= bc.box_max[k])) return false;
    return true;
  };
  std::vector<double> area(n);
  for (const auto& bc : scene.thermal_bcs) {
    if (bc.kind == Kind::Fixed) {
      int count = 0;
      for (int j = 0; j < n; ++j)
        if (in_box(bc, p.position[j])) {
          p.boundary.fixed[j] = 1;
          temperature[j] = bc.temperature;
          ++count;
        }
      if (count == 0)
        throw ConfigError("thermal_bc.min", "", "the box of this fixed-temperature condition contains no particle",
                          scene.file, bc.line);
      continue;
    }
    if (bc.kind != Kind::Convection && bc.kind != Kind::Flux) continue;
    std::fill(area.begin(), area.end(), 0.0);
    for (const auto& f : faces)
      if (!covered(f) && in_box(bc, f.centre)) area[f.particle] += f.area;
    int count = 0;
    for (int j = 0; j < n; ++j) {
      if (area[j] == 0.0) continue;
      ++count;
      // One condition: the particle's faces' areas add. Several on one particle: the
      // largest area is kept, convection keeps the last h.
      if (bc.kind == Kind::Convection) {
        p.boundary.convection_h[j] = bc.h;
        p.boundary.convection_t_inf[j] = bc.t_inf;
      } else {
        p.boundary.flux[j] = bc.flux;
      }
      p.boundary.surface_length[j] = std::max(p.boundary.surface_length[j], area[j]);
    }
    if (count == 0)
      throw ConfigError("thermal_bc.kind", "", "this condition found no free surface (inside its box, if any)",
                        scene.file, bc.line);
  }
  p.setup(temperature);
}

template void build_conduction_problem<2>(const Scene&, ConductionProblem<2>&, std::vector<double>&, std::vector<int>&);
template void build_conduction_problem<3>(const Scene&, ConductionProblem<3>&, std::vector<double>&, std::vector<int>&);

}  // namespace thermosph
