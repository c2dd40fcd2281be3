// Kernel evaluation, velocity gradient, density and constitutive update.

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "mechanics/passes.hpp"
#include "sph/errors.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
void evaluate_kernels(MechanicsState<D>& s) {
  auto& p = s.particles;
  evaluate_pair_kernel<D>(s.options.kernel, p.template get<Field::Position>(), p.template get<Field::SmoothingLength>(),
                          s.neighbours, s.kernel);
  if (s.options.kernel_correction) {
    const auto& m = p.template get<Field::Mass>();
    const auto& rho = p.template get<Field::Density>();
    std::vector<double> volume(p.size());
    for (int j = 0; j < p.size(); ++j) volume[j] = m[j] / rho[j];
    Array<Mat<D>> corr;
    kernel_gradient_correction<D>(p.template get<Field::Position>(), volume, s.neighbours, s.kernel, corr);
    auto& out = p.template get<Field::KernelCorrection>();
    std::copy(corr.begin(), corr.end(), out.begin());
  }
}

namespace {

// Half-list velocity gradient (eq 13). Each pair (j, k > j) is visited once; with
// r_jk = r_j - r_k, v_jk = v_j - v_k and grad_k W_kj = -grad_j W_jk, both rows receive
// the same terms weighted by the partner's mass:
//   row j: -m_k v_jk (x) grad_j W_jk,  m_k v_jk . grad_j W_jk
//   row k: -m_j v_jk (x) grad_j W_jk,  m_j v_jk . grad_j W_jk
// Row j accumulates in registers, row k in the pass's RowAccumulator (as compute_forces).
// InlineKernel: W and grad_j W_jk are computed here from r and written to the upper
// entries only (the force pass reads those; complete_lower_entries fills the rest for
// the consumers of the full list). Otherwise they come from evaluate_kernels.
template <int D, bool InlineKernel, typename K>
void velocity_gradient_pairs(MechanicsState<D>& s) {
  auto& p = s.particles;
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& h = p.template get<Field::SmoothingLength>();
  const auto& body = p.template get<Field::BodyId>();
  const auto& pressure = p.template get<Field::Pressure>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  const auto& list = s.neighbours;
  const int n = p.real_count();
  const bool unilateral = s.options.contact == ContactMode::Unilateral && s.bodies.size() > 1;
  s.contact_active.assign(list.entries(), 1);
  auto& kernel = s.kernel;
  if constexpr (InlineKernel) {
    kernel.w.resize(list.entries());
    kernel.grad_w.resize(list.entries());
    kernel.w_self.resize(list.rows());
    kernel.active.resize(list.entries());
    kernel.active_end.resize(list.rows());
    kernel.support = K::support;
    kernel.lower_current = false;
  }
  constexpr int stride = D * D + 1;
  RowAccumulator& sums = s.scratch_rows;
  sums.prepare(n, stride, ThreadTeam::get().size());
  ThreadTeam::get().run([&](int t, int team) {
    // Each thread zeroes its own block of rows: then in the cache of the core that fills it.
    const RowAccumulator::Block block = sums.begin_block(t, team);
    const auto mine = sums.view<stride>(t, block);
    for (int j = block.begin; j < block.end; ++j) {
      // Plain scalar accumulators: an Eigen 2x2 accumulator here compiled (GCC 12,
      // AVX-512) to a store-forwarding stall that made this pass 3x slower.
      double acc[stride] = {};
      // Row j's values in locals: the stores below (kernel cache, row k's buffer) are
      // doubles too, so the compiler would otherwise reload x_j, v_j every pair.
      const double m_j = m[j], h_j = h[j];
      double x_j[D], v_j[D];
      for (int a = 0; a < D; ++a) {
        x_j[a] = x[j][a];
        v_j[a] = v[j][a];
      }
      const int row_begin = list.upper[j], row_end = list.end(j);
      if constexpr (InlineKernel) {
        kernel.w_self[j] = K::w(0.0, h_j);
        // The row's kernel values first, in a loop of its own (sph/pair_kernel.cpp,
        // vectorised), then the pair terms from the just-written, cache-hot values.
        evaluate_row_kernel<D, K>(x_j, h_j, list.neighbours.data(), x.data()->data(), h.data(), row_begin, row_end,
                                  kernel.w.data(), kernel.grad_w.data()->data());
      }
      // Only the entries within the support: the skin's have W = grad W = 0, so every
      // pair term here and in the force pass is exactly zero for them.
      if constexpr (InlineKernel)
        kernel.active_end[j] = compact_supported_entries(kernel.w.data(), row_begin, row_end, kernel.active.data());
      const int active_end = kernel.active_end[j];
      // The arrays through restrict locals: read through the vectors, every pointer was
      // loaded again after each store to row k's sums (perf annotate: the load of m's data
      // pointer the hottest instruction of the pass).
      const int* __restrict active = kernel.active.data();
      const int* __restrict neighbours = list.neighbours.data();
      const double* __restrict v_ = v.data()->data();
      const double* __restrict m_ = m.data();
      const double* __restrict grad_w = kernel.grad_w.data()->data();
      for (int i = row_begin; i < active_end; ++i) {
        const int e = active[i];
        const int k = neighbours[e];
        double vjk[D], gw[D];
        for (int a = 0; a < D; ++a) {
          vjk[a] = v_j[a] - v_[k * D + a];
          gw[a] = grad_w[e * D + a];
        }
        const bool contact_pair = k < n ? unilateral && body[k] != body[j] : !s.walls[s.ghost_wall[k - n]].symmetry;
        if (contact_pair) {
          // Unilateral contact (between bodies, and with a rigid wall's ghosts): the
          // pair is in contact while it closes or while the normal stress across it
          // (mean of the two, at the start of the step) is compressive; otherwise the
          // faces are free and can separate. The same flag gates the momentum pair
          // term, so work and energy stay consistent. Symmetry planes hold tension.
          // Both tests are symmetric in j and k, so the flag holds for both entries.
          const Vec<D> rv = x[j] - x[k];
          const Mat3 sigma_mean = 0.5 * (S[j] + S[k]) - 0.5 * (pressure[j] + pressure[k]) * Mat3::Identity();
          const double normal_stress = rv.dot(sigma_mean.template topLeftCorner<D, D>() * rv);
          double closing = 0.0;
          for (int a = 0; a < D; ++a) closing += vjk[a] * rv[a];
          const bool active = closing < 0.0 || normal_stress < 0.0;
          s.contact_active[e] = active;
          if (list.mirror[e] >= 0) s.contact_active[list.mirror[e]] = active;
          if (!active) continue;
        }
        double vg = 0.0;
        for (int a = 0; a < D; ++a) vg += vjk[a] * gw[a];
        const double m_k = m_[k];
        for (int a = 0; a < D; ++a)
          for (int b = 0; b < D; ++b) acc[a * D + b] -= m_k * vjk[a] * gw[b];
        acc[D * D] += m_k * vg;
        if (k < n) {
          double* out_k = mine.target(k);
          for (int a = 0; a < D; ++a)
            for (int b = 0; b < D; ++b) out_k[a * D + b] -= m_j * vjk[a] * gw[b];
          out_k[D * D] += m_j * vg;
        }
      }
      double* row = mine.row(j);
      for (int i = 0; i < stride; ++i) row[i] += acc[i];
    }
  });
  sums.add_overflow();
}

}  // namespace

template <int D>
void velocity_gradient(MechanicsState<D>& s) {
  auto& p = s.particles;
  const auto& rho = p.template get<Field::Density>();
  auto& grad = p.template get<Field::VelocityGradient>();
  auto& drho = p.template get<Field::DensityRate>();
  const int n = p.real_count();
  const bool corrected = s.options.kernel_correction;
  const Array<Mat<D>>* corr = corrected ? &p.template get<Field::KernelCorrection>() : nullptr;
  // The corrected gradient needs the whole kernel cache first (evaluate_kernels); the
  // plain one evaluates the kernel inside the pair loop.
  with_kernel<D>(s.options.kernel, [&](auto k) {
    using K = decltype(k);
    if (corrected)
      velocity_gradient_pairs<D, false, K>(s);
    else
      velocity_gradient_pairs<D, true, K>(s);
  });
  const RowAccumulator& sums = s.scratch_rows;
  // A streaming loop: threaded only where it outweighs a fork (sph/parallel.hpp).
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      const double* acc = sums.row(j);
      Mat<D> l;
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) l(a, b) = acc[a * D + b];
      // L_j = (1/rho_j) sum_k m_k (v_k - v_j) (x) grad_j W_jk: the weighting of eq 15,
      // so that the stress power sigma:L/rho matches the momentum equation's work
      // pair by pair, and tr L = -(drho/dt)/rho matches eq 13.
      l /= rho[j];
      grad[j] = corrected ? Mat<D>(l * (*corr)[j]) : l;
      // Continuity (eq 13): with the corrected gradient, drho/dt = -rho tr L_corr, so
      // the density follows the particles' true volume change (exact for a linear
      // velocity field) instead of the lattice moment's reading of it.
      drho[j] = corrected ? -rho[j] * grad[j].trace() : acc[D * D];
    }
  });
}

template <int D>
void integrate_density(MechanicsState<D>& s) {
  auto& rho = s.particles.template get<Field::Density>();
  const auto& drho = s.particles.template get<Field::DensityRate>();
  const int n = s.particles.real_count();
  const double dt = s.dt;
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) rho[j] += dt * drho[j];
  });
}

template <int D>
void density_summation(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& rho = p.template get<Field::Density>();
  const auto& m = p.template get<Field::Mass>();
  const auto& list = s.neighbours;
  const int n = p.real_count();
  complete_lower_entries(list, s.kernel);
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      double sum = m[j] * s.kernel.w_self[j];
      for (int e = list.begin(j); e < list.end(j); ++e) sum += m[list.neighbours[e]] * s.kernel.w[e];
      rho[j] = sum;
    }
  });
}

namespace {

struct PlaneStrainConstants {
  double shear_modulus = 0.0, hardening_modulus = 0.0, yield_stress = 0.0, longitudinal_modulus = 0.0;
};

PlaneStrainConstants plane_strain_constants(const Material& m) {
  const double k = m.eos == EosKind::MieGruneisen ? m.density * m.mg_sound_speed * m.mg_sound_speed : m.bulk_modulus();
  return {m.shear_modulus(), m.hardening_modulus(), m.yield_stress, k + 4.0 / 3.0 * m.shear_modulus()};
}

/// State of one particle in plane strain (S_xz = S_yz = 0, L_zz = 0) or axisymmetric
/// (z = theta: L_thth = v_r / r), updated in place.
struct PlaneStrainPoint {
  double sxx, syy, szz, sxy, pressure, plastic_strain, energy;
};
struct PlaneStrainResult {
  double plastic_work_density, flow_stress, sound_speed;
};

/// The general update (jaumann_trial_stress, j2_radial_return, eos_pressure, the
/// energy of eq 15) written out for the four plane-strain components: no 3x3
/// products on zeros. With D = sym L, w = (L_xy - L_yx)/2 (Omega = [[0, w], [-w, 0]]):
///   (Omega S - S Omega)_xx = 2 w S_xy,  _yy = -2 w S_xy,  _xy = w (S_yy - S_xx),  _zz = 0;
///   S* = S + dt (2 G (D - tr D/3 I) + Omega S - S Omega);
///   q* = sqrt(3/2 S*:S*); above sigma_y = (sigma_s + H eps_p) f(T) the closed-form return
///   deps = (q* - sigma_y)/(3G + f H), S = S* (sigma_y + f H deps)/q*  (f = 1 at the
///   reference temperature or without softening);
///   e += dt (sigma_old + sigma_new)/2 : D / rho;  c = sqrt((K + 4G/3)/rho).
/// Johnson-Cook materials (johnson_cook) take the general return mapping, radial_return,
/// on the trial deviator built from these components; it may throw (a return that does
/// not converge).
[[gnu::always_inline]] inline PlaneStrainResult plane_strain_update(PlaneStrainPoint& q, double lxx, double lxy,
                                                                    double lyx, double lyy, double lzz, double rho,
                                                                    double dt, const Material& mat,
                                                                    const PlaneStrainConstants& k,
                                                                    bool thermal_strength, bool thermal_eos,
                                                                    double temperature, bool johnson_cook) {
  const double dxy = 0.5 * (lxy + lyx), w = 0.5 * (lxy - lyx), third_tr = (lxx + lyy + lzz) / 3.0;
  const double g2 = 2.0 * k.shear_modulus;
  const double old_xx = q.sxx - q.pressure, old_yy = q.syy - q.pressure, old_zz = q.szz - q.pressure, old_xy = q.sxy;
  double txx = q.sxx + dt * (g2 * (lxx - third_tr) + 2.0 * w * q.sxy);
  double tyy = q.syy + dt * (g2 * (lyy - third_tr) - 2.0 * w * q.sxy);
  double tzz = q.szz + dt * (g2 * (lzz - third_tr));
  double txy = q.sxy + dt * (g2 * dxy + w * (q.syy - q.sxx));
  PlaneStrainResult out{0.0, 0.0, 0.0};
  if (johnson_cook) {  // Johnson-Cook at T: the general return
    Mat3 trial = Mat3::Zero();
    trial(0, 0) = txx;
    trial(1, 1) = tyy;
    trial(2, 2) = tzz;
    trial(0, 1) = trial(1, 0) = txy;
    const ReturnMapping r = radial_return(trial, q.plastic_strain, temperature, dt, mat);
    txx = r.deviatoric_stress(0, 0);
    tyy = r.deviatoric_stress(1, 1);
    tzz = r.deviatoric_stress(2, 2);
    txy = r.deviatoric_stress(0, 1);
    q.plastic_strain += r.plastic_strain_increment;
    out.plastic_work_density = r.plastic_work_density;
    out.flow_stress = r.flow_stress;
  } else {
    // Bilinear: radial_return's closed form at T (j2_radial_return's operations where the
    // strength does not depend on T: f = 1). sigma_y = (sigma_s + H eps_p) f(T); above it
    // deps = (q* - sigma_y)/(3G + f H), S = S* (sigma_y + f H deps)/q*. Melted (T at or
    // above melt_temperature): S = 0, deps = q*/(3G), the work q*^2/(6G), sigma_y = 0.
    const double qv = std::sqrt(1.5 * (txx * txx + tyy * tyy + tzz * tzz + 2.0 * txy * txy));
    const double f = thermal_strength ? bilinear_thermal_factor(mat, temperature) : 1.0;
    const bool melted = thermal_strength && mat.bilinear_melted_at(temperature);
    const double fh = k.hardening_modulus * f;
    const double sigma_y = (k.yield_stress + k.hardening_modulus * q.plastic_strain) * f;
    out.flow_stress = melted ? 0.0 : sigma_y;
    if (melted) {
      const double deps = qv / (3.0 * k.shear_modulus);
      txx = tyy = tzz = txy = 0.0;
      q.plastic_strain += deps;
      out.plastic_work_density = qv * qv / (6.0 * k.shear_modulus);
    } else if (qv > sigma_y) {
      const double deps = (qv - sigma_y) / (3.0 * k.shear_modulus + fh);
      const double sigma_y_new = sigma_y + fh * deps;
      const double scale = sigma_y_new / qv;
      txx *= scale;
      tyy *= scale;
      tzz *= scale;
      txy *= scale;
      q.plastic_strain += deps;
      out.plastic_work_density = sigma_y_new * deps;
      out.flow_stress = sigma_y_new;
    }
  }
  q.sxx = txx;
  q.syy = tyy;
  q.szz = tzz;
  q.sxy = txy;
  // The EOS sees the energy (and temperature) at the start of the step (explicit).
  q.pressure = thermal_eos ? eos_pressure(mat, rho, q.energy, temperature) : eos_pressure(mat, rho, q.energy);
  const double power = (old_xx + txx - q.pressure) * lxx + (old_yy + tyy - q.pressure) * lyy +
                       (old_zz + tzz - q.pressure) * lzz + 2.0 * (old_xy + txy) * dxy;  // (sigma_old + sigma_new) : D
  q.energy += dt * 0.5 * power / rho;
  out.sound_speed = std::sqrt(k.longitudinal_modulus / rho);
  return out;
}

/// The material of every body, or -1 where the bodies differ.
template <int D>
int shared_material(const MechanicsState<D>& s) {
  if (s.bodies.empty()) return -1;
  const int material = s.bodies[0].material;
  for (const auto& b : s.bodies)
    if (b.material != material) return -1;
  return material;
}

/// update_stress in plane strain where every row has one bilinear material (at T where
/// it softens, melts or expands: Thermal): plane_strain_update many lanes wide. One row
/// at a time it was division-bound (eight divisions and two square roots per row: 1
/// thread, 16 ns per particle-step on bar_wall; at T through radial_return's 3 x 3 form,
/// 2 threads 18 ns on bar_wall_thermal). The rows go through a chunk of contiguous
/// buffers (GCC's tuning here gathers no strided rows: copied in and out one by one)
/// and the update runs on the buffers, its branches as lane masks. The same operations
/// as the general loop, rounded differently in the last bit on a few rows from the
/// second step on (GCC fuses multiply-adds by context: this loop and a scalar call of
/// plane_strain_update outside it agree bit for bit, the general loop does not).
template <bool WithFlow, bool Thermal>
void plane_strain_bilinear_block(MechanicsState<2>& s, const Material& mat, const PlaneStrainConstants& k, double* flow,
                                 int begin, int end) {
  auto& p = s.particles;
  const double* rho = p.get<Field::Density>().data();
  const double* grad = p.get<Field::VelocityGradient>().data()->data();
  double* S = p.get<Field::DeviatoricStress>().data()->data();
  double* pressure = p.get<Field::Pressure>().data();
  double* eps_p = p.get<Field::EffectivePlasticStrain>().data();
  double* wp = p.get<Field::PlasticWork>().data();
  double* wp_rate = p.get<Field::PlasticWorkRate>().data();
  double* e = p.get<Field::InternalEnergy>().data();
  double* c = p.get<Field::SoundSpeed>().data();
  const double dt = s.dt;
  // At T: the temperature field (the material's reference temperature where the scene
  // has none) and which of the strength and the EOS depend on it.
  const double* temperature = Thermal && p.has(Field::Temperature) ? p.get<Field::Temperature>().data() : nullptr;
  const bool thermal_strength = Thermal && mat.temperature_dependent_strength();
  const bool thermal_eos = Thermal && mat.temperature_dependent_eos();
  constexpr int chunk = 64;
  struct Rows {
    double sxx[chunk], syy[chunk], szz[chunk], sxy[chunk], pressure[chunk], plastic_strain[chunk], energy[chunk];
    double lxx[chunk], lxy[chunk], lyx[chunk], lyy[chunk], rho[chunk], work[chunk], flow[chunk], sound[chunk];
    double temperature[chunk];
  } b;
  for (int first = begin; first < end; first += chunk) {
    const int count = std::min(chunk, end - first);
    for (int i = 0; i < count; ++i) {
      const int j = first + i;
      const double* sj = S + 9 * j;    // 3 x 3, column-major
      const double* l = grad + 4 * j;  // 2 x 2, column-major
      b.sxx[i] = sj[0];
      b.syy[i] = sj[4];
      b.szz[i] = sj[8];
      b.sxy[i] = sj[3];
      b.pressure[i] = pressure[j];
      b.plastic_strain[i] = eps_p[j];
      b.energy[i] = e[j];
      b.lxx[i] = l[0];
      b.lyx[i] = l[1];
      b.lxy[i] = l[2];
      b.lyy[i] = l[3];
      b.rho[i] = rho[j];
      if constexpr (Thermal) b.temperature[i] = temperature ? temperature[j] : mat.reference_temperature;
    }
#pragma omp simd
    for (int i = 0; i < count; ++i) {
      PlaneStrainPoint q{b.sxx[i], b.syy[i], b.szz[i], b.sxy[i], b.pressure[i], b.plastic_strain[i], b.energy[i]};
      const PlaneStrainResult r =
          Thermal ? plane_strain_update(q, b.lxx[i], b.lxy[i], b.lyx[i], b.lyy[i], 0.0, b.rho[i], dt, mat, k,
                                        thermal_strength, thermal_eos, b.temperature[i], false)
                  : plane_strain_update(q, b.lxx[i], b.lxy[i], b.lyx[i], b.lyy[i], 0.0, b.rho[i], dt, mat, k, false,
                                        false, 0.0, false);
      b.sxx[i] = q.sxx;
      b.syy[i] = q.syy;
      b.szz[i] = q.szz;
      b.sxy[i] = q.sxy;
      b.pressure[i] = q.pressure;
      b.plastic_strain[i] = q.plastic_strain;
      b.energy[i] = q.energy;
      b.work[i] = r.plastic_work_density;
      b.flow[i] = r.flow_stress;
      b.sound[i] = r.sound_speed;
    }
    for (int i = 0; i < count; ++i) {
      const int j = first + i;
      double* sj = S + 9 * j;
      sj[0] = b.sxx[i];
      sj[4] = b.syy[i];
      sj[8] = b.szz[i];
      sj[3] = sj[1] = b.sxy[i];
      pressure[j] = b.pressure[i];
      eps_p[j] = b.plastic_strain[i];
      e[j] = b.energy[i];
      wp[j] += b.work[i] / rho[j];
      wp_rate[j] = b.work[i] / (rho[j] * dt);
      if constexpr (WithFlow) flow[j] = b.flow[i];
      c[j] = b.sound[i];
    }
  }
}

}  // namespace

template <int D>
RowSweep stress_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const double dt = s.dt;
  // Per material: does the strength (or the EOS) depend on temperature? Isothermal
  // bilinear materials take the closed-form return and the plain EOS, as before the
  // coupling existed, so mechanics-only scenes pay nothing for it.
  std::vector<unsigned char> thermal_strength(s.materials.size()), thermal_eos(s.materials.size());
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    thermal_strength[i] = m.temperature_dependent_strength();
    thermal_eos[i] = m.temperature_dependent_eos();
  }
  // Plane strain (and axisymmetric) takes a component-wise path, thermal materials
  // included (bilinear at T in closed form, Johnson-Cook through radial_return): with one
  // bilinear material everywhere in plane strain the many-lane loop, else one row at a
  // time (below). Its constants per material: G, H, sigma_s, and the longitudinal modulus
  // for c.
  std::vector<PlaneStrainConstants> plane(s.materials.size());
  // The out-of-plane strain rate: 0 in plane strain, L_thth = v_r / r axisymmetric.
  const bool hoop = p.has(Field::HoopStrainRate);
  for (std::size_t i = 0; i < s.materials.size(); ++i) plane[i] = plane_strain_constants(s.materials[i]);
  if constexpr (D == 2) {
    const int material = shared_material(s);
    if (!hoop && material >= 0 && s.materials[material].strength == StrengthModel::Bilinear) {
      double* flow = p.has(Field::FlowStress) ? p.template get<Field::FlowStress>().data() : nullptr;
      const Material* mat = &s.materials[material];
      const bool thermal = thermal_strength[material] || thermal_eos[material];
      return {n, local_update_parallel_min(),
              [state = &s, mat, k = plane[material], flow, thermal](int begin, int end) {
                if (thermal)
                  flow ? plane_strain_bilinear_block<true, true>(*state, *mat, k, flow, begin, end)
                       : plane_strain_bilinear_block<false, true>(*state, *mat, k, nullptr, begin, end);
                else
                  flow ? plane_strain_bilinear_block<true, false>(*state, *mat, k, flow, begin, end)
                       : plane_strain_bilinear_block<false, false>(*state, *mat, k, nullptr, begin, end);
                return std::numeric_limits<double>::infinity();
              }};
    }
  }
  // No exception may leave the team: a failed return mapping is recorded (the first row
  // in index order: the least over the rows) and reported by report_stress_failure.
  // The fields, looked up once per step (not once per chunk of the sweep).
  struct Rows {
    const double* rho;
    const int* body;
    const Mat<D>* grad;
    double *pressure, *eps_p, *wp, *wp_rate, *e, *c;
    Mat3* S;
    // Temperature enters the strength law and the EOS (thermal expansion) only where the
    // scene carries it; otherwise every material sits at its reference temperature.
    const double *temperature, *hoop;
    double* flow;
  } rows{p.template get<Field::Density>().data(),
         p.template get<Field::BodyId>().data(),
         p.template get<Field::VelocityGradient>().data(),
         p.template get<Field::Pressure>().data(),
         p.template get<Field::EffectivePlasticStrain>().data(),
         p.template get<Field::PlasticWork>().data(),
         p.template get<Field::PlasticWorkRate>().data(),
         p.template get<Field::InternalEnergy>().data(),
         p.template get<Field::SoundSpeed>().data(),
         p.template get<Field::DeviatoricStress>().data(),
         p.has(Field::Temperature) ? p.template get<Field::Temperature>().data() : nullptr,
         hoop ? p.template get<Field::HoopStrainRate>().data() : nullptr,
         p.has(Field::FlowStress) ? p.template get<Field::FlowStress>().data() : nullptr};
  return {n, local_update_parallel_min(),
          [state = &s, dt, n, rows, thermal_strength = std::move(thermal_strength),
           thermal_eos = std::move(thermal_eos), plane = std::move(plane)](int begin, int end) {
            const MechanicsState<D>& s = *state;
            const auto [rho, body, grad, pressure, eps_p, wp, wp_rate, e, c, S, temperature, hoop, flow] = rows;
            int failed = n;
            for (int j = begin; j < end; ++j) {
              const int material = s.bodies[body[j]].material;
              const Material& mat = s.materials[material];
              if constexpr (D == 2) {
                PlaneStrainPoint q{S[j](0, 0), S[j](1, 1), S[j](2, 2), S[j](0, 1), pressure[j], eps_p[j], e[j]};
                PlaneStrainResult r;
                const double t_j = temperature ? temperature[j] : mat.reference_temperature;
                try {
                  r = plane_strain_update(q, grad[j](0, 0), grad[j](0, 1), grad[j](1, 0), grad[j](1, 1),
                                          hoop ? hoop[j] : 0.0, rho[j], dt, mat, plane[material],
                                          thermal_strength[material], thermal_eos[material], t_j,
                                          mat.strength == StrengthModel::JohnsonCook);
                } catch (...) {
                  failed = std::min(failed, j);
                  continue;
                }
                S[j](0, 0) = q.sxx;
                S[j](1, 1) = q.syy;
                S[j](2, 2) = q.szz;
                S[j](0, 1) = S[j](1, 0) = q.sxy;
                pressure[j] = q.pressure;
                eps_p[j] = q.plastic_strain;
                e[j] = q.energy;
                wp[j] += r.plastic_work_density / rho[j];
                wp_rate[j] = r.plastic_work_density / (rho[j] * dt);
                if (flow) flow[j] = r.flow_stress;
                c[j] = r.sound_speed;
                continue;
              }
              const double t_j = temperature ? temperature[j] : mat.reference_temperature;
              const Mat3 l = embed3<D>(grad[j]);  // plane strain: L_zz = 0, s_zz still evolves
              const Mat3 d = 0.5 * (l + l.transpose());
              const Mat3 sigma_old = S[j] - pressure[j] * Mat3::Identity();

              const Mat3 trial = jaumann_trial_stress(S[j], l, mat.shear_modulus(), dt);
              ReturnMapping r;
              if (!thermal_strength[material]) {
                r = j2_radial_return(trial, eps_p[j], mat);
              } else {
                try {
                  r = radial_return(trial, eps_p[j], t_j, dt, mat);
                } catch (...) {
                  failed = std::min(failed, j);
                  continue;
                }
              }
              S[j] = r.deviatoric_stress;
              eps_p[j] += r.plastic_strain_increment;
              wp[j] += r.plastic_work_density / rho[j];
              wp_rate[j] = r.plastic_work_density / (rho[j] * dt);
              if (flow) flow[j] = r.flow_stress;

              // The EOS sees the energy (and temperature) at the start of the step (explicit).
              pressure[j] =
                  thermal_eos[material] ? eos_pressure(mat, rho[j], e[j], t_j) : eos_pressure(mat, rho[j], e[j]);
              const Mat3 sigma_new = S[j] - pressure[j] * Mat3::Identity();
              e[j] += dt * (0.5 * (sigma_old + sigma_new)).cwiseProduct(d).sum() / rho[j];
              c[j] = mat.longitudinal_speed(rho[j]);
            }
            return static_cast<double>(failed);
          }};
}

template <int D>
void report_stress_failure(MechanicsState<D>& s, double failed_row) {
  const auto& p = s.particles;
  if (!(failed_row < p.real_count())) return;
  const int j = static_cast<int>(failed_row);
  const auto& id = p.template get<Field::ParticleId>();
  const auto& eps_p = p.template get<Field::EffectivePlasticStrain>();
  const std::vector<double>* temperature = p.has(Field::Temperature) ? &p.template get<Field::Temperature>() : nullptr;
  std::ostringstream msg;
  msg << "unstable at step " << s.step << ", t = " << s.time << " s: the return mapping failed at particle id " << id[j]
      << " (eps_p = " << eps_p[j] << ", T = " << (temperature ? (*temperature)[j] : 0.0) << " K, dt = " << s.dt
      << " s)";
  throw InstabilityError(msg.str(), s.step, s.time, id[j]);
}

template <int D>
void update_stress(MechanicsState<D>& s) {
  report_stress_failure(s, sweep_least(stress_sweep(s)));
}

#define THERMOSPH_INSTANTIATE(D)                          \
  template void evaluate_kernels<D>(MechanicsState<D>&);  \
  template void velocity_gradient<D>(MechanicsState<D>&); \
  template void integrate_density<D>(MechanicsState<D>&); \
  template void density_summation<D>(MechanicsState<D>&); \
  template void update_stress<D>(MechanicsState<D>&);     \
  template RowSweep stress_sweep<D>(MechanicsState<D>&);  \
  template void report_stress_failure<D>(MechanicsState<D>&, double);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
