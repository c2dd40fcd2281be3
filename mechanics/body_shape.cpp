#include "mechanics/body_shape.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>
#include <vector>

#include "sph/kernels.hpp"

namespace thermosph {

namespace {

/// phi(x) of one body's particles, bucketed in square cells of the kernel's support.
class VolumeFraction {
 public:
  VolumeFraction(std::vector<Vec<2>> x, std::vector<double> volume, double h)
      : x_(std::move(x)), volume_(std::move(volume)), h_(h), cell_(2.0 * h) {
    for (int i = 0; i < static_cast<int>(x_.size()); ++i)
      cells_[key(cell_of(x_[i][0]), cell_of(x_[i][1]))].push_back(i);
  }
  double operator()(const Vec<2>& p) const {
    const long cx = cell_of(p[0]), cy = cell_of(p[1]);
    double phi = 0.0;
    for (long i = cx - 1; i <= cx + 1; ++i)
      for (long j = cy - 1; j <= cy + 1; ++j) {
        const auto it = cells_.find(key(i, j));
        if (it == cells_.end()) continue;
        for (int k : it->second) phi += volume_[k] * CubicSpline<2>::w((p - x_[k]).norm(), h_);
      }
    return phi;
  }

 private:
  long cell_of(double v) const { return static_cast<long>(std::floor(v / cell_)); }
  static long long key(long i, long j) {
    return (static_cast<long long>(i) << 32) ^ static_cast<long long>(j & 0xffffffffL);
  }
  std::vector<Vec<2>> x_;
  std::vector<double> volume_;
  double h_, cell_;
  std::unordered_map<long long, std::vector<int>> cells_;
};

/// The run of phi >= level along origin + t e that contains t = 0 (or, if phi(origin) < level,
/// the nearest sample with phi >= level within `search`): returns [t_lo, t_hi], the crossings
/// interpolated linearly between samples `step` apart; {0, 0} if the line misses the body.
std::pair<double, double> inside_run(const VolumeFraction& phi, const Vec<2>& origin, const Vec<2>& e, double step,
                                     double search, double level, double reach) {
  if (!(level > 0.0)) return {0.0, 0.0};  // no body material on this line to measure
  auto at = [&](double t) { return phi(origin + t * e) - level; };
  double t0 = 0.0;
  if (at(0.0) < 0.0) {
    bool found = false;
    for (double d = step; d <= search && !found; d += step)
      for (double sgn : {-1.0, 1.0})
        if (!found && at(sgn * d) >= 0.0) {
          t0 = sgn * d;
          found = true;
        }
    if (!found) return {0.0, 0.0};
  }
  auto edge = [&](double dir) {
    double t = t0, f = at(t);
    for (;;) {  // ends: phi vanishes beyond the body's particles (within `reach`), and level > 0
      const double tn = t + dir * step, fn = at(tn);
      if (!(fn >= 0.0)) return t + dir * step * (std::isfinite(fn) ? f / (f - fn) : 0.0);  // crossing
      if (std::abs(tn) > reach) return tn;  // cannot happen for a finite body: a guard, not a measure
      t = tn;
      f = fn;
    }
  };
  return {edge(-1.0), edge(1.0)};
}

}  // namespace

BodyShape measure_body(const MechanicsState<2>& s, int b) {
  const auto& x = s.particles.get<Field::Position>();
  const auto& m = s.particles.get<Field::Mass>();
  const auto& rho = s.particles.get<Field::Density>();
  const auto& body = s.particles.get<Field::BodyId>();
  const auto& eps = s.particles.get<Field::EffectivePlasticStrain>();
  const Body<2>& info = s.bodies[b];
  const int axis = std::abs(info.initial_velocity[1]) > std::abs(info.initial_velocity[0]) ? 1 : 0;
  const int other = 1 - axis;
  const bool forward = info.initial_velocity[axis] >= 0.0;
  BodyShape shape;

  // Extreme-particle measures (the original definition, unchanged).
  double lo = 1e300, hi = -1e300;
  std::vector<Vec<2>> xb;
  std::vector<double> vb;
  Vec<2> centroid = Vec<2>::Zero();
  for (int j = 0; j < s.particles.real_count(); ++j)
    if (body[j] == b) {
      lo = std::min(lo, x[j][axis]);
      hi = std::max(hi, x[j][axis]);
      shape.max_plastic_strain = std::max(shape.max_plastic_strain, eps[j]);
      xb.push_back(x[j]);
      vb.push_back(m[j] / rho[j]);
      centroid += x[j];
    }
  if (xb.empty()) return shape;
  // After an instability a body may hold non-finite positions or densities: no outline then.
  for (std::size_t i = 0; i < xb.size(); ++i)
    if (!xb[i].allFinite() || !(vb[i] > 0.0 && std::isfinite(vb[i]))) return shape;
  centroid /= static_cast<double>(xb.size());
  shape.length = hi - lo + info.spacing[axis];
  const double face = forward ? hi : lo;
  double wlo = 1e300, whi = -1e300;
  for (const Vec<2>& p : xb)
    if (std::abs(p[axis] - face) < info.spacing[axis]) {
      wlo = std::min(wlo, p[other]);
      whi = std::max(whi, p[other]);
    }
  shape.face_width = whi - wlo + info.spacing[other];

  // Outline measures.
  const double dp = info.spacing.minCoeff();
  Vec<2> lo_x = xb.front(), hi_x = xb.front();
  for (const Vec<2>& p : xb) {
    lo_x = lo_x.cwiseMin(p);
    hi_x = hi_x.cwiseMax(p);
  }
  const VolumeFraction phi(std::move(xb), std::move(vb), 1.3 * dp);
  const double step = dp / 20.0;
  Vec<2> e_axis = Vec<2>::Zero(), e_other = Vec<2>::Zero();
  e_axis[axis] = 1.0;
  e_other[other] = 1.0;
  const double reach = (hi_x - lo_x).norm() + 4.0 * dp;  // the body's extent and its kernel support
  const auto [a_lo, a_hi] = inside_run(phi, centroid, e_axis, step, 2.0 * dp, 0.5, reach);
  shape.outline_length = a_hi - a_lo;
  // The face row: half a spacing inside the impact-face outline, on the centroid's line.
  Vec<2> row = centroid;
  row[axis] += forward ? a_hi - 0.5 * info.spacing[axis] : a_lo + 0.5 * info.spacing[axis];
  // On the face row phi is already below 1 (the face is half a spacing away), and at a
  // square corner phi is close to the product of the two half-plane fractions: the
  // lateral edge of the face row is where phi falls to half its value on the axis.
  const auto [w_lo, w_hi] = inside_run(phi, row, e_other, step, 2.0 * dp, 0.5 * phi(row), reach);
  shape.outline_face_width = w_hi - w_lo;
  return shape;
}

}  // namespace thermosph
