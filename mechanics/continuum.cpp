// Kernel evaluation, velocity gradient, density and constitutive update.
#include <cmath>
#include <sstream>

#include "mechanics/passes.hpp"
#include "sph/errors.hpp"
#include "sph/parallel.hpp"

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

template <int D>
void velocity_gradient(MechanicsState<D>& s) {
  auto& p = s.particles;
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& body = p.template get<Field::BodyId>();
  const auto& pressure = p.template get<Field::Pressure>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  auto& grad = p.template get<Field::VelocityGradient>();
  auto& drho = p.template get<Field::DensityRate>();
  const auto& list = s.neighbours;
  const int n = p.real_count();
  const bool unilateral = s.options.contact == ContactMode::Unilateral && s.bodies.size() > 1;
  s.contact_active.assign(list.entries(), 1);
  const bool corrected = s.options.kernel_correction;
  const Array<Mat<D>>* corr = corrected ? &p.template get<Field::KernelCorrection>() : nullptr;
#pragma omp parallel for schedule(static)
  for (int j = 0; j < n; ++j) {
    // Plain scalar accumulators: an Eigen 2x2 accumulator here compiles (GCC 12,
    // AVX-512) to a store-forwarding stall that made this pass 3x slower.
    double l_acc[D][D] = {};
    double rate = 0.0;
    for (int e = list.begin(j); e < list.end(j); ++e) {
      const int k = list.neighbours[e];
      const Vec<D> vjk = v[j] - v[k];
      const bool contact_pair = k < n ? unilateral && body[k] != body[j] : !s.walls[s.ghost_wall[k - n]].symmetry;
      if (contact_pair) {
        // Unilateral contact (between bodies, and with a rigid wall's ghosts): the
        // pair is in contact while it closes or while the normal stress across it
        // (mean of the two, at the start of the step) is compressive; otherwise the
        // faces are free and can separate. The same flag gates the momentum pair
        // term, so work and energy stay consistent. Symmetry planes hold tension.
        const Vec<D> r = x[j] - x[k];
        const Mat3 sigma_mean = 0.5 * (S[j] + S[k]) - 0.5 * (pressure[j] + pressure[k]) * Mat3::Identity();
        const double normal_stress = r.dot(sigma_mean.template topLeftCorner<D, D>() * r);
        const bool active = vjk.dot(r) < 0.0 || normal_stress < 0.0;
        s.contact_active[e] = active;
        if (!active) continue;
      }
      const Vec<D>& gw = s.kernel.grad_w[e];
      for (int a = 0; a < D; ++a)
        for (int b = 0; b < D; ++b) l_acc[a][b] -= m[k] * vjk[a] * gw[b];
      rate += m[k] * vjk.dot(gw);
    }
    Mat<D> l;
    for (int a = 0; a < D; ++a)
      for (int b = 0; b < D; ++b) l(a, b) = l_acc[a][b];
    // L_j = (1/rho_j) sum_k m_k (v_k - v_j) (x) grad_j W_jk: the weighting of eq 15,
    // so that the stress power sigma:L/rho matches the momentum equation's work
    // pair by pair, and tr L = -(drho/dt)/rho matches eq 13.
    l /= rho[j];
    grad[j] = corrected ? Mat<D>(l * (*corr)[j]) : l;
    // Continuity (eq 13): with the corrected gradient, drho/dt = -rho tr L_corr, so
    // the density follows the particles' true volume change (exact for a linear
    // velocity field) instead of the lattice moment's reading of it.
    drho[j] = corrected ? -rho[j] * grad[j].trace() : rate;
  }
}

template <int D>
void integrate_density(MechanicsState<D>& s) {
  auto& rho = s.particles.template get<Field::Density>();
  const auto& drho = s.particles.template get<Field::DensityRate>();
  const int n = s.particles.real_count();
  const double dt = s.dt;
#pragma omp parallel for schedule(static)
  for (int j = 0; j < n; ++j) rho[j] += dt * drho[j];
}

template <int D>
void density_summation(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& rho = p.template get<Field::Density>();
  const auto& m = p.template get<Field::Mass>();
  const auto& list = s.neighbours;
  const int n = p.real_count();
#pragma omp parallel for schedule(static) if (n > streaming_parallel_min)
  for (int j = 0; j < n; ++j) {
    double sum = m[j] * s.kernel.w_self[j];
    for (int e = list.begin(j); e < list.end(j); ++e) sum += m[list.neighbours[e]] * s.kernel.w[e];
    rho[j] = sum;
  }
}

template <int D>
void update_stress(MechanicsState<D>& s) {
  auto& p = s.particles;
  const auto& rho = p.template get<Field::Density>();
  const auto& body = p.template get<Field::BodyId>();
  const auto& grad = p.template get<Field::VelocityGradient>();
  auto& pressure = p.template get<Field::Pressure>();
  auto& S = p.template get<Field::DeviatoricStress>();
  auto& eps_p = p.template get<Field::EffectivePlasticStrain>();
  auto& wp = p.template get<Field::PlasticWork>();
  auto& wp_rate = p.template get<Field::PlasticWorkRate>();
  auto& e = p.template get<Field::InternalEnergy>();
  auto& c = p.template get<Field::SoundSpeed>();
  // Temperature enters the strength law and the EOS (thermal expansion) only where
  // the scene carries it; otherwise every material sits at its reference temperature.
  const std::vector<double>* temperature = p.has(Field::Temperature) ? &p.template get<Field::Temperature>() : nullptr;
  std::vector<double>* flow = p.has(Field::FlowStress) ? &p.template get<Field::FlowStress>() : nullptr;
  const int n = p.real_count();
  const double dt = s.dt;
  // No exception may leave an OpenMP region: a failed return mapping is recorded
  // (the first row in index order) and reported after the loop.
  int failed_row = n;
  // Per material: does the strength (or the EOS) depend on temperature? Isothermal
  // bilinear materials take the closed-form return and the plain EOS, as before the
  // coupling existed, so mechanics-only scenes pay nothing for it.
  std::vector<unsigned char> thermal_strength(s.materials.size()), thermal_eos(s.materials.size());
  for (std::size_t i = 0; i < s.materials.size(); ++i) {
    const Material& m = s.materials[i];
    thermal_strength[i] = m.temperature_dependent_strength();
    thermal_eos[i] = m.expansion_coefficient != 0.0;
  }
#pragma omp parallel for schedule(static) reduction(min : failed_row)
  for (int j = 0; j < n; ++j) {
    const int material = s.bodies[body[j]].material;
    const Material& mat = s.materials[material];
    const double t_j = temperature ? (*temperature)[j] : mat.reference_temperature;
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
        failed_row = std::min(failed_row, j);
        continue;
      }
    }
    S[j] = r.deviatoric_stress;
    eps_p[j] += r.plastic_strain_increment;
    wp[j] += r.plastic_work_density / rho[j];
    wp_rate[j] = r.plastic_work_density / (rho[j] * dt);
    if (flow) (*flow)[j] = r.flow_stress;

    // The EOS sees the energy (and temperature) at the start of the step (explicit).
    pressure[j] = thermal_eos[material] ? eos_pressure(mat, rho[j], e[j], t_j) : eos_pressure(mat, rho[j], e[j]);
    const Mat3 sigma_new = S[j] - pressure[j] * Mat3::Identity();
    e[j] += dt * (0.5 * (sigma_old + sigma_new)).cwiseProduct(d).sum() / rho[j];
    c[j] = mat.longitudinal_speed(rho[j]);
  }
  if (failed_row < n) {
    const int j = failed_row;
    const auto& id = p.template get<Field::ParticleId>();
    std::ostringstream msg;
    msg << "unstable at step " << s.step << ", t = " << s.time << " s: the return mapping failed at particle id "
        << id[j] << " (eps_p = " << eps_p[j] << ", T = " << (temperature ? (*temperature)[j] : 0.0) << " K, dt = " << dt
        << " s)";
    throw InstabilityError(msg.str(), s.step, s.time, id[j]);
  }
}

#define THERMOSPH_INSTANTIATE(D)                          \
  template void evaluate_kernels<D>(MechanicsState<D>&);  \
  template void velocity_gradient<D>(MechanicsState<D>&); \
  template void integrate_density<D>(MechanicsState<D>&); \
  template void density_summation<D>(MechanicsState<D>&); \
  template void update_stress<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
