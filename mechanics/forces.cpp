// Momentum equation, artificial viscosity, artificial stress, wall power,
// artificial heat flux.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "mechanics/artificial_stress.hpp"
#include "mechanics/passes.hpp"
#include "sph/parallel.hpp"

namespace thermosph {

namespace {

// f^n for the artificial-stress weight; integer exponents (the usual n = 4)
// by repeated multiplication instead of pow.
inline double weight_power(double f, double exponent, int integer_exponent) {
  if (integer_exponent > 0) {
    double r = f;
    for (int i = 1; i < integer_exponent; ++i) r *= f;
    return r;
  }
  return std::pow(f, exponent);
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
  const int n_as_int = n_as == std::floor(n_as) ? static_cast<int>(n_as) : 0;
  Array<Mat<D>>* R = use_as ? &p.template get<Field::ArtificialStress>() : nullptr;

  // Viscosity coefficients per row: the pair takes the means a_jk = (a_j + a_k)/2,
  // b_jk = (b_j + b_k)/2. Constant: a = alpha, b = beta.
  // Switch: a_j = alpha_j, b_j = (beta/alpha) alpha_j; Balsara multiplies both by f_j.
  // Ghost rows carry their parent's alpha and velocity gradient (refresh_ghosts copies the
  // row; |div v| and |curl v| are unchanged by the mirror).
  const ArtificialViscosity& av = s.options.viscosity;
  const bool switched = av.switched(), balsara = av.balsara;
  const std::vector<double>* alpha_j = switched ? &p.template get<Field::ViscosityAlpha>() : nullptr;
  const auto& grad = p.template get<Field::VelocityGradient>();
  const double beta_per_alpha = switched && av.alpha > 0.0 ? av.beta / av.alpha : 0.0;  // parser: alpha > 0
  // Per-row coefficients only where they vary; the constant form keeps two scalars in the pair loop.
  const bool per_row = switched || balsara;
  std::vector<double>& visc_a = s.scratch_viscosity_a;
  std::vector<double>& visc_b = s.scratch_viscosity_b;
  visc_a.resize(per_row ? all : 0);
  visc_b.resize(per_row ? all : 0);

  // Per-particle pre-pass (real and ghost rows): A = sigma/rho^2 in the D x D plane.
  std::vector<unsigned char>& tensile = s.scratch_flags;
  tensile.assign(all, 0);
#pragma omp parallel for schedule(static)
  for (int j = 0; j < all; ++j) {
    const Mat<D> sigma = S[j].template topLeftCorner<D, D>() - pressure[j] * Mat<D>::Identity();
    A[j] = sigma / (rho[j] * rho[j]);
    if (use_as) {
      (*R)[j] = artificial_stress_of<D>(sigma, rho[j], eps_as);
      tensile[j] = !(*R)[j].isZero(0.0);
    }
    if (per_row) {
      const double f = balsara ? balsara_factor<D>(grad[j], c[j], h[j]) : 1.0;
      const double a = switched ? (*alpha_j)[j] : av.alpha;
      visc_a[j] = f * a;
      visc_b[j] = f * (switched ? beta_per_alpha * a : av.beta);
    }
  }

  const double eta2 = av.eta * av.eta;
  const double w_unit = s.kernel_at_spacing_unit;
  const double dt = s.dt;

  // Half list with per-thread accumulation buffers: each pair (j, k > j) is
  // computed once and its equal-and-opposite force applied to both particles, so
  // momentum balance holds pair by pair. Thread t owns a private buffer; the
  // buffers are summed in thread order, so the result depends only on the thread
  // count, never on scheduling.
  constexpr int stride = D + 2;  // acceleration (D), viscous heating, artificial-stress heating
  const int threads = omp_get_max_threads();
  std::vector<double>& buffer = s.scratch_buffer;
  buffer.assign(static_cast<std::size_t>(threads) * n * stride, 0.0);
  std::fill(power.begin(), power.begin() + n, 0.0);

#pragma omp parallel
  {
    double* mine = buffer.data() + static_cast<std::size_t>(omp_get_thread_num()) * n * stride;
#pragma omp for schedule(static)
    for (int j = 0; j < n; ++j) {
      const double rho_j = rho[j], c_j = c[j], h_j = h[j], m_j = m[j];
      const Mat<D>& A_j = A[j];
      double out_j[stride] = {};  // row j in registers; k rows go to the thread buffer
      double wall_power = 0.0;
      for (int e_ = list.upper[j]; e_ < list.end(j); ++e_) {
        const int k = list.neighbours[e_];
        const Vec<D>& gw = s.kernel.grad_w[e_];
        // Scalar components and explicit loops (unrolled for D = 2, 3): Eigen
        // fixed-size temporaries here compiled to store-forwarding stalls.
        double r[D], vjk[D], r2 = 0.0, vr = 0.0, vg = 0.0;
        for (int a = 0; a < D; ++a) {
          r[a] = x[j][a] - x[k][a];
          vjk[a] = v[j][a] - v[k][a];
          r2 += r[a] * r[a];
          vr += vjk[a] * r[a];
          vg += vjk[a] * gw[a];
        }
        const double hbar = 0.5 * (h_j + h[k]);
        double pi = 0.0;
        if (vr < 0.0) {
          const double mu = hbar * vr / (r2 + eta2 * hbar * hbar);
          const double a_jk = per_row ? 0.5 * (visc_a[j] + visc_a[k]) : av.alpha;
          const double b_jk = per_row ? 0.5 * (visc_b[j] + visc_b[k]) : av.beta;
          pi = (-a_jk * 0.5 * (c_j + c[k]) * mu + b_jk * mu * mu) / (0.5 * (rho_j + rho[k]));
        }
        // X = sigma_j/rho_j^2 + sigma_k/rho_k^2 (+ f^n (R_j + R_k)), applied to grad W.
        double tg[D];
        const Mat<D>& A_k = A[k];
        for (int a = 0; a < D; ++a) {
          double sum = 0.0;
          for (int b = 0; b < D; ++b) sum += (A_j(a, b) + A_k(a, b)) * gw[b];
          tg[a] = sum;
        }
        double as_power = 0.0;                       // v_jk . f^n (R_j + R_k) grad W
        if (use_as && (tensile[j] || tensile[k])) {  // R = 0 for particles without tension
          double hd = hbar;
          for (int d = 1; d < D; ++d) hd *= hbar;
          const double f = s.kernel.w[e_] * hd / w_unit;  // W(r)/W(dp)
          const double fn = weight_power(f, n_as, n_as_int);
          const Mat<D>& R_j = (*R)[j];
          const Mat<D>& R_k = (*R)[k];
          for (int a = 0; a < D; ++a) {
            double sum = 0.0;
            for (int b = 0; b < D; ++b) sum += (R_j(a, b) + R_k(a, b)) * gw[b];
            tg[a] += fn * sum;
            as_power += vjk[a] * fn * sum;
          }
        }
        // Unilateral contact: an inter-body or wall pair that is not in contact (flag
        // set by the velocity-gradient pass) exchanges no stress, only viscosity while closing.
        const double stress_scale = s.contact_active[e_] ? 1.0 : 0.0;
        // Pair terms per unit m_j m_k: force on j is m_k q, on k it is -m_j q.
        // Heating of each side: 1/2 m_other (Pi v_jk.gw) and -1/2 m_other (v_jk . f^n R gw):
        // the artificial stress does work, and this counterpart keeps the balance exact.
        double q[D];
        for (int a = 0; a < D; ++a) q[a] = stress_scale * tg[a] - pi * gw[a];
        const double visc = 0.5 * pi * vg, art = -0.5 * stress_scale * as_power;
        for (int a = 0; a < D; ++a) out_j[a] += m[k] * q[a];
        out_j[D] += m[k] * visc;
        out_j[D + 1] += m[k] * art;
        if (k < n) {
          double* out_k = mine + static_cast<std::size_t>(k) * stride;
          for (int a = 0; a < D; ++a) out_k[a] -= m_j * q[a];
          out_k[D] += m_j * visc;
          out_k[D + 1] += m_j * art;
        } else {
          // Ghost pair: energy the wall exchanges with j, i.e. what is left of the
          // pairwise-antisymmetric momentum + energy sums when k is not integrated:
          // m_j [v_j . m_k q + sigma_j : (m_k/rho_j^2)(v_k - v_j) (x) gw + heats],
          // with sigma_j / rho_j^2 = A_j (the velocity gradient skipped this pair when
          // it was out of contact: so does the internal-energy term).
          double vp = 0.0, ie = 0.0;
          for (int a = 0; a < D; ++a) {
            vp += v[j][a] * q[a];
            double sg = 0.0;
            for (int b = 0; b < D; ++b) sg += A_j(a, b) * gw[b];
            ie -= vjk[a] * sg;
          }
          wall_power += m_j * m[k] * (vp + stress_scale * ie + visc + art);
        }
      }
      double* row = mine + static_cast<std::size_t>(j) * stride;
      for (int i = 0; i < stride; ++i) row[i] += out_j[i];
      power[j] = wall_power;
    }
  }

  // Ordered reduction over the thread buffers.
#pragma omp parallel for schedule(static)
  for (int j = 0; j < n; ++j) {
    double acc[D] = {}, visc = 0.0, art = 0.0;
    for (int t = 0; t < threads; ++t) {
      const double* b = buffer.data() + (static_cast<std::size_t>(t) * n + j) * stride;
      for (int d = 0; d < D; ++d) acc[d] += b[d];
      visc += b[D];
      art += b[D + 1];
    }
    for (int d = 0; d < D; ++d) a[j][d] = acc[d];
    heat[j] = visc;
    e[j] += dt * (visc + art);
    wv[j] += dt * visc;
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
#pragma omp parallel for schedule(static) if (n > streaming_parallel_min)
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

#define THERMOSPH_INSTANTIATE(D)                       \
  template void compute_forces<D>(MechanicsState<D>&); \
  template void artificial_heat_flux<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
