#include "mechanics/geometry.hpp"


#include <algorithm>
#include <cmath>
#include <numbers>

#include "sph/pair_kernel.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

namespace {
struct GeometryNames {
  const char* key;    // the scene file's and summary.json's spelling
  const char* label;  // for people
};
GeometryNames names_of(Geometry g) {
  switch (g) {
    case Geometry::Axisymmetric:
      return {"axisymmetric", "axisymmetric (r, z)"};
    case Geometry::ThreeD:
      return {"3d", "3D"};
    case Geometry::PlaneStrain:
      break;
  }
  return {"plane_strain", "plane strain"};
}
}  // namespace

const char* geometry_name(Geometry g) { return names_of(g).key; }
const char* geometry_label(Geometry g) { return names_of(g).label; }

template <int D>
const std::vector<double>& conserved_mass(const MechanicsState<D>& s) {
  if constexpr (D == 2)
    if (s.options.geometry == Geometry::Axisymmetric) return s.particles.template get<Field::RingMass>();
  return s.particles.template get<Field::Mass>();
}

void axisymmetric_planar_mass(MechanicsState<2>& s) {
  auto& p = s.particles;
  const auto& x = p.get<Field::Position>();
  const auto& h = p.get<Field::SmoothingLength>();
  const auto& ring = p.get<Field::RingMass>();
  auto& m = p.get<Field::Mass>();
  const int n = p.real_count();
  const double two_pi = 2.0 * std::numbers::pi;
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) m[j] = ring[j] / (two_pi * axis_radius(x[j][0], h[j]));
  });
}

void axisymmetric_hoop_rate(MechanicsState<2>& s) {
  auto& p = s.particles;
  const auto& x = p.get<Field::Position>();
  const auto& v = p.get<Field::Velocity>();
  const auto& h = p.get<Field::SmoothingLength>();
  const auto& m = p.get<Field::Mass>();
  const auto& rho = p.get<Field::Density>();
  auto& hoop = p.get<Field::HoopStrainRate>();
  auto& drho = p.get<Field::DensityRate>();
  const auto& list = s.neighbours;
  const int n = p.real_count(), all = p.size();
  // L_thth = v_r / r, kernel-averaged (Shepard):
  //   L_thth,j = sum_k V_k (v_r/r)_k W_jk / sum_k V_k W_jk   (k = j included, V = m / rho).
  // Taken per particle, v_r / r made a particle-scale mode in the plastic zone at the
  // axis: (S_rr - S_thth)/(rho r) with noise of alternating sign between neighbours,
  // growing until the particles disordered (Taylor bar at 8 us, measured: energy balance
  // off by 2.65% / 1.23% at 2 592 / 10 368 particles with the raw ratio, 1.09% / 0.62%
  // averaged). The average is exact for v_r = a r.
  // v_r / r is even in r (a mirror ghost has both negated); r is floored at the axis band.
  // Half list, as the velocity gradient: each pair (j, k > j) once, from its upper entry
  // (current whatever pass evaluated the kernel), row j's sums in registers, row k's in
  // the pass's RowAccumulator (reproducible for a thread count).
  // The full list read half its kernel values through the mirror index, scattered.
  const int threads = ThreadTeam::get().size();
  std::vector<double>& scratch = s.scratch_buffer;  // free between the pair passes
  scratch.assign(2 * static_cast<std::size_t>(all), 0.0);
  double* ratio = scratch.data();
  double* volume = ratio + all;
  RowAccumulator& sums = s.scratch_rows;  // per row: sum V_k W_jk (v_r/r)_k, sum V_k W_jk
  sums.prepare(n, 2, threads);
  parallel_blocks(all, streaming_parallel_min(), [&](int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const double r = x[k][0];
      ratio[k] = (r < 0.0 ? -v[k][0] : v[k][0]) / axis_radius(std::abs(r), h[k]);
      volume[k] = m[k] / rho[k];
    }
  });
  const double* w = s.kernel.w.data();
  const int* neighbours = list.neighbours.data();
  ThreadTeam::get().run([&](int t, int team) {
    const RowAccumulator::Block block = sums.begin_block(t, team);
    const auto mine = sums.view<2>(t, block);
    for (int j = block.begin; j < block.end; ++j) {
      const double v_j = volume[j], vr_j = volume[j] * ratio[j];
      double sum = 0.0, weight = 0.0;
      for (int e = list.upper[j]; e < list.end(j); ++e) {
        const int k = neighbours[e];
        const double w_jk = w[e];
        sum += volume[k] * w_jk * ratio[k];
        weight += volume[k] * w_jk;
        if (k < n) {
          double* out_k = mine.target(k);
          out_k[0] += vr_j * w_jk;
          out_k[1] += v_j * w_jk;
        }
      }
      double* row = mine.row(j);
      row[0] += sum;
      row[1] += weight;
    }
  });
  sums.add_overflow();
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      const double self = volume[j] * s.kernel.w_self[j];
      const double* row = sums.row(j);
      const double sum = self * ratio[j] + row[0], weight = self + row[1];
      hoop[j] = sum / weight;
      drho[j] -= rho[j] * hoop[j];
    }
  });
}

void axisymmetric_hoop_forces(MechanicsState<2>& s) {
  auto& p = s.particles;
  const auto& x = p.get<Field::Position>();
  const auto& h = p.get<Field::SmoothingLength>();
  const auto& rho = p.get<Field::Density>();
  const auto& S = p.get<Field::DeviatoricStress>();
  const auto& ring = p.get<Field::RingMass>();
  const auto& m = p.get<Field::Mass>();
  auto& a = p.get<Field::Acceleration>();
  auto& power = p.get<Field::WallPower>();
  const int n = p.real_count();
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      // rho a_r = d sigma_rr/dr + d sigma_rz/dz + (sigma_rr - sigma_thth)/r,
      // rho a_z = d sigma_rz/dr + d sigma_zz/dz + sigma_rz/r: the planar force pass did
      // the derivatives. The pressure cancels in sigma_rr - sigma_thth = S_rr - S_thth.
      const double r = x[j][0];
      if (r > kAxisBand * h[j]) {
        const double scale = 1.0 / (rho[j] * r);
        a[j][0] += (S[j](0, 0) - S[j](2, 2)) * scale;
        a[j][1] += S[j](0, 1) * scale;
      }
      power[j] *= ring[j] / m[j];  // planar (per m of ring) -> the whole ring: 2 pi r
    }
  });
}

template const std::vector<double>& conserved_mass<2>(const MechanicsState<2>&);
template const std::vector<double>& conserved_mass<3>(const MechanicsState<3>&);

}  // namespace thermosph
