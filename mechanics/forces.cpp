// Momentum equation, artificial viscosity, artificial stress, wall power,
// artificial heat flux.
#include <Eigen/Eigenvalues>
#include <cmath>

#include "mechanics/passes.hpp"

namespace thermosph {

namespace {

// Monaghan (2000) artificial stress for one particle: rotate sigma to principal
// axes, R'_aa = -eps sigma'_aa / rho^2 where sigma'_aa > 0 (tension), rotate back.
template <int D>
Mat<D> artificial_stress_of(const Mat<D>& sigma, double rho, double epsilon) {
  Eigen::SelfAdjointEigenSolver<Mat<D>> eig(sigma);
  Vec<D> rp = Vec<D>::Zero();
  for (int a = 0; a < D; ++a)
    if (eig.eigenvalues()[a] > 0.0) rp[a] = -epsilon * eig.eigenvalues()[a] / (rho * rho);
  return eig.eigenvectors() * rp.asDiagonal() * eig.eigenvectors().transpose();
}

}  // namespace

template <int D>
void compute_forces(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count(), all = p.size();
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& h = p.template get<Field::SmoothingLength>();
  const auto& c = p.template get<Field::SoundSpeed>();
  const auto& pressure = p.template get<Field::Pressure>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  const auto& body = p.template get<Field::BodyId>();
  auto& A = p.template get<Field::StressOverRho2>();
  auto& a = p.template get<Field::Acceleration>();
  auto& heat = p.template get<Field::ViscousHeatingRate>();
  auto& wv = p.template get<Field::ViscousWork>();
  auto& e = p.template get<Field::InternalEnergy>();
  auto& power = p.template get<Field::WallPower>();
  const auto& list = s.neighbours;

  const double eps_as = s.options.artificial_stress.epsilon;
  const bool use_as = eps_as > 0.0;
  const double n_as = s.options.artificial_stress.exponent;
  Array<Mat<D>>* R = use_as ? &p.template get<Field::ArtificialStress>() : nullptr;

  // Per-particle pre-pass (real and ghost rows): A = sigma/rho^2 in the D x D plane.
#pragma omp parallel for schedule(static)
  for (int j = 0; j < all; ++j) {
    const Mat<D> sigma = S[j].template topLeftCorner<D, D>() - pressure[j] * Mat<D>::Identity();
    A[j] = sigma / (rho[j] * rho[j]);
    if (use_as) (*R)[j] = artificial_stress_of<D>(sigma, rho[j], eps_as);
  }

  const double alpha = s.options.viscosity.alpha, beta = s.options.viscosity.beta;
  const double eta2 = s.options.viscosity.eta * s.options.viscosity.eta;
  const bool unilateral = s.options.contact == ContactMode::Unilateral && s.bodies.size() > 1;
  const double w_unit = s.kernel_at_spacing_unit;
  const double dt = s.dt;

#pragma omp parallel for schedule(static)
  for (int j = 0; j < n; ++j) {
    Vec<D> acc = Vec<D>::Zero();
    double visc_heat = 0.0, wall_power = 0.0;
    for (int e_ = list.begin(j); e_ < list.end(j); ++e_) {
      const int k = list.neighbours[e_];
      const Vec<D>& gw = s.kernel.grad_w[e_];
      const Vec<D> r = x[j] - x[k];
      const Vec<D> vjk = v[j] - v[k];
      const double vr = vjk.dot(r);
      const double hbar = 0.5 * (h[j] + h[k]);

      double pi = 0.0;
      if (vr < 0.0) {
        const double mu = hbar * vr / (r.squaredNorm() + eta2 * hbar * hbar);
        pi = (-alpha * 0.5 * (c[j] + c[k]) * mu + beta * mu * mu) / (0.5 * (rho[j] + rho[k]));
      }
      Mat<D> t = A[j] + A[k];
      if (use_as) {
        double hd = hbar;
        for (int d = 1; d < D; ++d) hd *= hbar;
        const double f = s.kernel.w[e_] * hd / w_unit;  // W(r)/W(dp)
        t += std::pow(f, n_as) * ((*R)[j] + (*R)[k]);
      }
      Vec<D> stress_force = t * gw;
      // Unilateral contact: bodies push, never pull: an attractive inter-body
      // stress term (force on j pointing towards k) is dropped.
      if (unilateral && k < n && body[k] != body[j] && stress_force.dot(r) < 0.0) stress_force.setZero();
      const Vec<D> pair = m[k] * (stress_force - pi * gw);
      acc += pair;
      const double heat_jk = 0.5 * m[k] * pi * vjk.dot(gw);
      visc_heat += heat_jk;
      if (k >= n) {
        // Ghost pair: energy the wall exchanges with j, i.e. what is left of the
        // pairwise-antisymmetric momentum + energy sums when k is not integrated:
        // m_j [v_j . pair + sigma_j : (V_k/rho_j)(v_k - v_j) (x) gw + heat_jk].
        const Mat<D> sigma_j = A[j] * (rho[j] * rho[j]);
        const double ie = (m[k] / (rho[k] * rho[j])) * ((-vjk) .dot(sigma_j * gw));
        wall_power += m[j] * (v[j].dot(pair) + ie + heat_jk);
      }
    }
    a[j] = acc;
    heat[j] = visc_heat;
    power[j] = wall_power;
    e[j] += dt * visc_heat;
    wv[j] += dt * visc_heat;
  }
}

template <int D>
void artificial_heat_flux(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& h = p.template get<Field::SmoothingLength>();
  const auto& c = p.template get<Field::SoundSpeed>();
  const auto& grad = p.template get<Field::VelocityGradient>();
  auto& e = p.template get<Field::InternalEnergy>();
  const auto& list = s.neighbours;
  const double g1 = s.options.artificial_heat.g1, g2 = s.options.artificial_heat.g2;
  const double eta2 = s.options.viscosity.eta * s.options.viscosity.eta;
  std::vector<double> zeta(p.size()), rate(n);
  // Ghost rows carry their parent's velocity gradient (copied by refresh_ghosts).
  for (int j = 0; j < p.size(); ++j) zeta[j] = g1 * h[j] * c[j] + g2 * h[j] * h[j] * std::abs(grad[j].trace());
#pragma omp parallel for schedule(static)
  for (int j = 0; j < n; ++j) {
    double r_sum = 0.0;
    for (int e_ = list.begin(j); e_ < list.end(j); ++e_) {
      const int k = list.neighbours[e_];
      const Vec<D> r = x[j] - x[k];
      const double hbar = 0.5 * (h[j] + h[k]);
      r_sum += m[k] * (zeta[j] + zeta[k]) * (e[j] - e[k]) * r.dot(s.kernel.grad_w[e_]) /
               (0.5 * (rho[j] + rho[k]) * (r.squaredNorm() + eta2 * hbar * hbar));
    }
    rate[j] = r_sum;
  }
  for (int j = 0; j < n; ++j) e[j] += s.dt * rate[j];
}

#define THERMOSPH_INSTANTIATE(D)                              \
  template void compute_forces<D>(MechanicsState<D>&);        \
  template void artificial_heat_flux<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
