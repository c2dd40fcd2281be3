#include "mechanics/body_shape.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <unordered_map>
#include <vector>

#include "sph/kernels.hpp"

namespace thermosph {

namespace {

/// phi(x) of one body's particles, bucketed in cubic cells of the kernel's support.
template <int D>
class VolumeFraction {
 public:
  VolumeFraction(std::vector<Vec<D>> x, std::vector<double> volume, double h)
      : x_(std::move(x)), volume_(std::move(volume)), h_(h), cell_(2.0 * h) {
    for (int i = 0; i < static_cast<int>(x_.size()); ++i) cells_[key(cell_of(x_[i]))].push_back(i);
  }
  double operator()(const Vec<D>& p) const {
    const std::array<long, 3> c = cell_of(p);
    double phi = 0.0;
    std::array<long, 3> n{0, 0, 0};
    const long span_z = D == 3 ? 1 : 0;
    for (n[2] = c[2] - span_z; n[2] <= c[2] + span_z; ++n[2])
      for (n[1] = c[1] - 1; n[1] <= c[1] + 1; ++n[1])
        for (n[0] = c[0] - 1; n[0] <= c[0] + 1; ++n[0]) {
          const auto it = cells_.find(key(n));
          if (it == cells_.end()) continue;
          for (int k : it->second) phi += volume_[k] * CubicSpline<D>::w((p - x_[k]).norm(), h_);
        }
    return phi;
  }

 private:
  std::array<long, 3> cell_of(const Vec<D>& v) const {
    std::array<long, 3> c{0, 0, 0};
    for (int d = 0; d < D; ++d) c[d] = static_cast<long>(std::floor(v[d] / cell_));
    return c;
  }
  // 21 bits per axis (cells of 2.6 particle spacings: any body the reader accepts).
  static long long key(const std::array<long, 3>& c) {
    return ((c[0] & 0x1fffffL) << 42) | ((c[1] & 0x1fffffL) << 21) | (c[2] & 0x1fffffL);
  }
  std::vector<Vec<D>> x_;
  std::vector<double> volume_;
  double h_, cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

/// The outer crossings of phi = level along origin + t e, |t| <= reach: walking in from
/// each end, the first sample with phi >= level; returns [t_lo, t_hi], interpolated
/// linearly between samples `step` apart; {0, 0} if the line misses the body. A void
/// inside the body (particles parted at a stagnation point, say) does not cut it.
template <int D>
std::pair<double, double> outer_crossings(const VolumeFraction<D>& phi, const Vec<D>& origin, const Vec<D>& e,
                                          double step, double level, double reach) {
  if (!(level > 0.0)) return {0.0, 0.0};  // no body material on this line to measure
  auto at = [&](double t) { return phi(origin + t * e) - level; };
  auto edge = [&](double dir) -> std::optional<double> {
    double t = dir * reach, f = at(t);  // phi = 0 out there: beyond the body's support
    for (double tn = t - dir * step; dir * tn >= -reach; tn -= dir * step) {
      const double fn = at(tn);
      if (fn >= 0.0) return tn + dir * step * (fn / (fn - f));  // f < 0 <= fn
      t = tn;
      f = fn;
    }
    return std::nullopt;
  };
  const auto lo = edge(-1.0), hi = edge(1.0);
  if (!lo || !hi) return {0.0, 0.0};
  return {*lo, *hi};
}

}  // namespace

template <int D>
BodyShape measure_body(const MechanicsState<D>& s, int b) {
  const auto& x = s.particles.template get<Field::Position>();
  const auto& m = s.particles.template get<Field::Mass>();
  const auto& rho = s.particles.template get<Field::Density>();
  const auto& body = s.particles.template get<Field::BodyId>();
  const auto& eps = s.particles.template get<Field::EffectivePlasticStrain>();
  const Body<D>& info = s.bodies[b];
  int axis = 0;
  for (int d = 1; d < D; ++d)
    if (std::abs(info.initial_velocity[d]) > std::abs(info.initial_velocity[axis])) axis = d;
  std::vector<int> across;  // the axes across the impact axis, in order
  for (int d = 0; d < D; ++d)
    if (d != axis) across.push_back(d);
  const bool forward = info.initial_velocity[axis] >= 0.0;
  BodyShape shape;

  // Extreme-particle measures (the original definition, unchanged).
  double lo = 1e300, hi = -1e300;
  std::vector<Vec<D>> xb;
  std::vector<double> vb;
  Vec<D> centroid;
  int peak = -1;
  for (int j = 0; j < s.particles.real_count(); ++j)
    if (body[j] == b) {
      if (peak < 0 || eps[j] > eps[peak]) peak = j;
      xb.push_back(x[j]);
      vb.push_back(m[j] / rho[j]);
    }
  if (xb.empty()) return shape;
  shape.max_plastic_strain = eps[peak];
  shape.max_plastic_strain_position.assign(x[peak].data(), x[peak].data() + D);
  // After an instability a body may hold non-finite positions or densities: no outline then.
  for (std::size_t i = 0; i < xb.size(); ++i)
    if (!xb[i].allFinite() || !(vb[i] > 0.0 && std::isfinite(vb[i]))) return shape;
  // Behind a symmetry plane the body touches (3D or plane strain; the (r, z) axis is
  // measured as a radius) is its mirror image: measure the whole body, images included.
  // Between two parallel planes it touches (a slab of an endless body, e.g. held in
  // uniaxial strain) there is no whole body: those planes are not mirrored. Nor is a
  // plane across the impact axis: it holds the impact face itself (a half of two bodies
  // meeting head-on), whose width is the measure; mirrored, the doubled body's leading
  // face would be the image's rear face.
  const double touch_distance = info.spacing.maxCoeff();
  const std::size_t walls = s.walls.size();
  std::vector<char> touching(walls, 0);  // from the body's own particles, before any image
  if (s.options.geometry != Geometry::Axisymmetric)
    for (std::size_t w = 0; w < walls; ++w)
      if (s.walls[w].symmetry && !(std::abs(s.walls[w].normal[axis]) > 1e-12))
        for (const Vec<D>& p : xb)
          if ((p - s.walls[w].point).dot(s.walls[w].normal) < touch_distance) {
            touching[w] = 1;
            break;
          }
  std::vector<const Wall<D>*> mirrors;
  for (std::size_t w = 0; w < walls; ++w) {
    if (!touching[w]) continue;
    bool parallel_partner = false;
    for (std::size_t o = 0; o < walls; ++o)
      parallel_partner |= o != w && touching[o] && std::abs(s.walls[o].normal.dot(s.walls[w].normal)) > 1.0 - 1e-12;
    if (!parallel_partner) mirrors.push_back(&s.walls[w]);
  }
  for (const Wall<D>* w : mirrors) {
    const std::size_t n = xb.size();
    for (std::size_t i = 0; i < n; ++i) {
      xb.push_back(mirror_in_plane<D>(xb[i], w->point, w->normal));
      vb.push_back(vb[i]);
    }
  }
  centroid = Vec<D>::Zero();
  for (const Vec<D>& p : xb) {
    centroid += p;
    lo = std::min(lo, p[axis]);
    hi = std::max(hi, p[axis]);
  }
  centroid /= static_cast<double>(xb.size());
  shape.length = hi - lo + info.spacing[axis];
  const double face = forward ? hi : lo;
  for (int other : across) {
    double wlo = 1e300, whi = -1e300;
    for (const Vec<D>& p : xb)
      if (std::abs(p[axis] - face) < info.spacing[axis]) {
        wlo = std::min(wlo, p[other]);
        whi = std::max(whi, p[other]);
      }
    shape.face_widths.push_back(whi - wlo + info.spacing[other]);
  }
  for (double w : shape.face_widths) shape.face_width += w / static_cast<double>(across.size());

  // Outline measures.
  const double dp = info.spacing.minCoeff();
  Vec<D> lo_x = xb.front(), hi_x = xb.front();
  for (const Vec<D>& p : xb) {
    lo_x = lo_x.cwiseMin(p);
    hi_x = hi_x.cwiseMax(p);
  }
  const VolumeFraction<D> phi(std::move(xb), std::move(vb), 1.3 * dp);
  const double step = dp / 20.0;
  Vec<D> e_axis = Vec<D>::Zero();
  e_axis[axis] = 1.0;
  const double reach = (hi_x - lo_x).norm() + 4.0 * dp;  // the body's extent and its kernel support
  const auto [a_lo, a_hi] = outer_crossings(phi, centroid, e_axis, step, 0.5, reach);
  shape.outline_length = a_hi - a_lo;
  // The face row: half a spacing inside the impact-face outline, on the centroid's line.
  Vec<D> row = centroid;
  row[axis] += forward ? a_hi - 0.5 * info.spacing[axis] : a_lo + 0.5 * info.spacing[axis];
  // On the face row phi is already below 1 (the face is half a spacing away), and at a
  // square corner phi is close to the product of the two half-plane fractions: the
  // lateral edge of the face row is where phi falls to half its value on the axis.
  const double level = 0.5 * phi(row);
  for (int other : across) {
    Vec<D> e_other = Vec<D>::Zero();
    e_other[other] = 1.0;
    const auto [w_lo, w_hi] = outer_crossings(phi, row, e_other, step, level, reach);
    shape.outline_face_widths.push_back(w_hi - w_lo);
  }
  for (double w : shape.outline_face_widths) shape.outline_face_width += w / static_cast<double>(across.size());
  return shape;
}

template BodyShape measure_body<2>(const MechanicsState<2>&, int);
template BodyShape measure_body<3>(const MechanicsState<3>&, int);

}  // namespace thermosph
