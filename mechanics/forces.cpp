// Momentum equation, artificial viscosity, artificial stress, wall power,
// artificial heat flux.

#include <algorithm>
#include <cmath>

#include "mechanics/artificial_stress.hpp"
#include "mechanics/passes.hpp"
#include "sph/parallel.hpp"
#include "sph/row_accumulator.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

namespace {

/// Inputs of the force pair loop, as raw arrays (rows: real then ghost).
template <int D>
struct ForceInputs {
  const double *x, *v, *m, *rho, *h, *c, *A, *R, *visc_g, *w, *grad_w;
  const unsigned char* contact;
  const int* neighbours;
  const int *active, *active_end;      // per row, its entries within the support (PairKernel::active)
  double alpha, beta, eta2, as_scale;  // as_scale = 1/W(dp, h = 1)
  double as_exponent;                  // n of f^n
  double as_onset;                     // weight max(f^n - as_onset, 0): 0 Monaghan's, 1 only closer than dp
};

// The half-list force loop. Each row j is done in two loops: the first computes the
// pair terms of every entry (j, k) with no store but to the row's scratch (one
// branch: the artificial stress's zero weights); the second applies them to the k rows
// (the pass's RowAccumulator) and takes the ghost pairs' wall power. The artificial
// stress (AS: 0 off, 1 the usual exponent n = 4, 2 any other, by pow) and PerRow are
// compile-time so the constant-viscosity, no-art-stress loop carries neither.
template <int D, int AS, bool PerRow>
void force_pairs(MechanicsState<D>& s, const ForceInputs<D>& in, RowAccumulator& sums, int threads) {
  const int n = s.particles.real_count();
  const auto& list = s.neighbours;
  auto& power = s.particles.template get<Field::WallPower>();
  constexpr int stride = D + 2;  // acceleration (D), viscous heating, artificial-stress heating
  constexpr int DD = D * D;
  const int longest = list.longest_upper;
  const std::size_t slab = static_cast<std::size_t>(longest) * (D + 2);
  std::vector<double>& pair_scratch = s.scratch_pairs;
  pair_scratch.resize(static_cast<std::size_t>(threads) * slab);
  sums.prepare(n, stride, threads);
  ThreadTeam::get().run([&](int t, int team) {
    const RowAccumulator::Block block = sums.begin_block(t, team);
    const auto mine = sums.view<stride>(t, block);
    double* q_row = pair_scratch.data() + static_cast<std::size_t>(t) * slab;  // [D][longest], visc, art
    for (int j = block.begin; j < block.end; ++j) {
      // The row's entries within the support (PairKernel::active).
      const int begin = list.upper[j], len = in.active_end[j] - begin;
      double x_j[D], v_j[D], A_j[DD], R_j[DD];
      for (int a = 0; a < D; ++a) {
        x_j[a] = in.x[j * D + a];
        v_j[a] = in.v[j * D + a];
      }
      for (int i = 0; i < DD; ++i) {
        A_j[i] = in.A[j * DD + i];
        R_j[i] = AS ? in.R[j * DD + i] : 0.0;
      }
      const double rho_j = in.rho[j], c_j = in.c[j], h_j = in.h[j];
      const double g_j = PerRow ? in.visc_g[j] : 1.0, alpha = in.alpha, beta = in.beta;
      double acc_0 = 0.0, acc_1 = 0.0, acc_2 = 0.0, acc_visc = 0.0, acc_art = 0.0;  // row j's sums, in registers
      double* q_out[D];
      for (int a = 0; a < D; ++a) q_out[a] = q_row + static_cast<std::size_t>(a) * longest;
      double* visc_out = q_row + static_cast<std::size_t>(D) * longest;
      double* art_out = visc_out + longest;
      // Locals for the loop: through `in` the compiler would reload every pointer
      // after each store to the row's scratch.
      const double* __restrict x_ = in.x;
      const double* __restrict v_ = in.v;
      const double* __restrict m_ = in.m;
      const double* __restrict rho_ = in.rho;
      const double* __restrict h_ = in.h;
      const double* __restrict c_ = in.c;
      const double* __restrict A_ = in.A;
      const double* __restrict R_ = in.R;
      const double* __restrict visc_g_ = in.visc_g;
      const double* __restrict w_ = in.w;
      const double* __restrict grad_w_ = in.grad_w;
      const unsigned char* __restrict contact_ = in.contact;
      const int* __restrict neighbours_ = in.neighbours;
      const int* __restrict active_ = in.active;
      const double eta2 = in.eta2, as_scale = in.as_scale, as_exponent = in.as_exponent, as_onset = in.as_onset;
      // Scalar on purpose: vectorised, its 16 gathers per pair made it slower (measured).
      for (int i = 0; i < len; ++i) {
        const int e = active_[begin + i];
        const int k = neighbours_[e];
        double r[D], vjk[D], gw[D], r2 = 0.0, vr = 0.0, vg = 0.0;
        for (int a = 0; a < D; ++a) {
          r[a] = x_j[a] - x_[k * D + a];
          vjk[a] = v_j[a] - v_[k * D + a];
          gw[a] = grad_w_[e * D + a];
          r2 += r[a] * r[a];
          vr += vjk[a] * r[a];
          vg += vjk[a] * gw[a];
        }
        const double hbar = 0.5 * (h_j + h_[k]);
        // Monaghan-Gingold viscosity, only while the pair closes (mu = 0 otherwise):
        //   mu = hbar min(v_jk.r_jk, 0) / (r^2 + eta^2 hbar^2),
        //   Pi = (-a_jk cbar mu + b_jk mu^2) / rhobar,  a_jk, b_jk the pair means,
        // with one division: mu = u/d, u = hbar min(v.r, 0), d = r^2 + eta^2 hbar^2,
        //   Pi = u (b_jk u - a_jk cbar d) / (d^2 rhobar).
        const double u = hbar * std::min(vr, 0.0), d = r2 + eta2 * hbar * hbar;
        const double g_jk = PerRow ? 0.5 * (g_j + visc_g_[k]) : 1.0;
        const double a_jk = alpha * g_jk, b_jk = beta * g_jk;
        const double pi = u * (b_jk * u - a_jk * 0.5 * (c_j + c_[k]) * d) / (d * d * 0.5 * (rho_j + rho_[k]));
        // X = sigma_j/rho_j^2 + sigma_k/rho_k^2 (+ f^n (R_j + R_k)), applied to grad W.
        double tg[D], as_power = 0.0;
        for (int a = 0; a < D; ++a) {
          double sum = 0.0;
          for (int b = 0; b < D; ++b) sum += (A_j[a + b * D] + A_[k * DD + a + b * D]) * gw[b];
          tg[a] = sum;
        }
        if constexpr (AS > 0) {
          // f = W(r)/W(dp) (Monaghan 2000, usually n = 4); R = 0 without tension. Weight
          // max(f^n - onset, 0): onset 0 is Monaghan's f^n (f^n >= 0, so bit for bit), onset 1
          // only pairs nearer than dp (f > 1 there: W falls with r).
          double hd = hbar;
          for (int d = 1; d < D; ++d) hd *= hbar;
          const double f = w_[e] * hd * as_scale;
          double fn;
          if constexpr (AS == 1) {
            const double f2 = f * f;  // n = 4, the usual choice: no pow
            fn = f2 * f2;
          } else {
            fn = std::pow(f, as_exponent);
          }
          fn = std::max(fn - as_onset, 0.0);
          // Only the weighted pairs (onset 1: most pairs are not nearer than dp; with
          // fn = 0 the terms add exact zeros, so the branch changes no bit).
          if (fn > 0.0)
            for (int a = 0; a < D; ++a) {
              double sum = 0.0;
              for (int b = 0; b < D; ++b) sum += (R_j[a + b * D] + R_[k * DD + a + b * D]) * gw[b];
              tg[a] += fn * sum;
              as_power += vjk[a] * fn * sum;  // v_jk . f^n (R_j + R_k) grad W
            }
        }
        // Unilateral contact: an inter-body or wall pair that is not in contact (flag
        // set by the velocity-gradient pass) exchanges no stress, only viscosity while closing.
        const double stress_scale = contact_[e] ? 1.0 : 0.0;
        // Pair terms per unit m_j m_k: force on j is m_k q, on k it is -m_j q.
        // Heating of each side: 1/2 m_other (Pi v_jk.gw) and -1/2 m_other (v_jk . f^n R gw):
        // the artificial stress does work, and this counterpart keeps the balance exact.
        const double m_k = m_[k];
        double q[D];
        for (int a = 0; a < D; ++a) {
          q[a] = stress_scale * tg[a] - pi * gw[a];
          q_out[a][i] = q[a];
        }
        acc_0 += m_k * q[0];
        if constexpr (D > 1) acc_1 += m_k * q[1];
        if constexpr (D > 2) acc_2 += m_k * q[2];
        const double visc = 0.5 * pi * vg, art = -0.5 * stress_scale * as_power;
        visc_out[i] = visc;
        art_out[i] = art;
        acc_visc += m_k * visc;
        acc_art += m_k * art;
      }
      const double m_j = m_[j];
      double wall_power = 0.0;
      // The locals, not `in`: the overflow call (rare) would make every pointer in `in` reload.
      for (int i = 0; i < len; ++i) {
        const int e = active_[begin + i];
        const int k = neighbours_[e];
        if (k < n) {
          double* out_k = mine.target(k);
          for (int a = 0; a < D; ++a) out_k[a] -= m_j * q_out[a][i];
          out_k[D] += m_j * visc_out[i];
          out_k[D + 1] += m_j * art_out[i];
        } else {
          // Ghost pair: energy the wall exchanges with j, i.e. what is left of the
          // pairwise-antisymmetric momentum + energy sums when k is not integrated:
          // m_j [v_j . m_k q + sigma_j : (m_k/rho_j^2)(v_k - v_j) (x) gw + heats],
          // with sigma_j / rho_j^2 = A_j (the velocity gradient skipped this pair when
          // it was out of contact: so does the internal-energy term).
          const double stress_scale = contact_[e] ? 1.0 : 0.0;
          double vp = 0.0, ie = 0.0;
          for (int a = 0; a < D; ++a) {
            vp += v_j[a] * q_out[a][i];
            double sg = 0.0;
            for (int b = 0; b < D; ++b) sg += A_j[a + b * D] * grad_w_[e * D + b];
            ie -= (v_j[a] - v_[k * D + a]) * sg;
          }
          wall_power += m_j * m_[k] * (vp + stress_scale * ie + visc_out[i] + art_out[i]);
        }
      }
      double* row = mine.row(j);
      const double acc[3] = {acc_0, acc_1, acc_2};
      for (int a = 0; a < D; ++a) row[a] += acc[a];
      row[D] += acc_visc;
      row[D + 1] += acc_art;
      power[j] = wall_power;
    }
  });
  sums.add_overflow();
}

}  // namespace

template <int D>
void compute_forces(MechanicsState<D>& s) {
  auto& p = s.particles;
  const int n = p.real_count(), all = p.size();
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

  const double eps_as = s.options.artificial_stress.epsilon;
  const bool use_as = eps_as > 0.0;
  Array<Mat<D>>* R = use_as ? &p.template get<Field::ArtificialStress>() : nullptr;
  double* as_work = use_as ? p.template get<Field::ArtificialStressWork>().data() : nullptr;

  // Viscosity coefficients per row: a_j = alpha g_j, b_j = beta g_j with one scale per
  // row, g_j = f_j alpha_j / alpha (switch; parser: alpha > 0) or f_j (constant form),
  // f_j Balsara's factor or 1; the pair takes the mean, a_jk = alpha (g_j + g_k)/2 and
  // b_jk = beta (g_j + g_k)/2 (= (a_j + a_k)/2, (b_j + b_k)/2). Constant: g = 1.
  // Ghost rows carry their parent's alpha and velocity gradient (refresh_ghosts copies the
  // row; |div v| and |curl v| are unchanged by the mirror).
  const ArtificialViscosity& av = s.options.viscosity;
  const bool switched = av.switched(), balsara = av.balsara;
  const std::vector<double>* alpha_j = switched ? &p.template get<Field::ViscosityAlpha>() : nullptr;
  const auto& grad = p.template get<Field::VelocityGradient>();
  const double inv_alpha = switched && av.alpha > 0.0 ? 1.0 / av.alpha : 0.0;  // parser: alpha > 0
  // Per-row scales only where they vary; the constant form keeps two scalars in the pair loop.
  const bool per_row = switched || balsara;
  std::vector<double>& visc_g = s.scratch_viscosity_scale;
  visc_g.resize(per_row ? all : 0);

  // Per-particle pre-pass (real and ghost rows): A = sigma/rho^2 in the D x D plane.
  parallel_blocks(all, local_update_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      const Mat<D> sigma = S[j].template topLeftCorner<D, D>() - pressure[j] * Mat<D>::Identity();
      A[j] = sigma / (rho[j] * rho[j]);
      if (use_as) (*R)[j] = artificial_stress_of<D>(sigma, rho[j], eps_as);
      if (per_row) {
        const double f = balsara ? balsara_factor<D>(grad[j], c[j], h[j]) : 1.0;
        visc_g[j] = switched ? f * ((*alpha_j)[j] * inv_alpha) : f;
      }
    }
  });

  ForceInputs<D> in;
  in.x = p.template get<Field::Position>().data()->data();
  in.v = p.template get<Field::Velocity>().data()->data();
  in.m = p.template get<Field::Mass>().data();
  in.rho = rho.data();
  in.h = h.data();
  in.c = c.data();
  in.A = A.data()->data();
  in.R = use_as ? R->data()->data() : nullptr;
  in.visc_g = per_row ? visc_g.data() : nullptr;
  in.w = s.kernel.w.data();
  in.grad_w = s.kernel.grad_w.data()->data();
  in.contact = s.contact_active.data();
  in.neighbours = s.neighbours.neighbours.data();
  in.active = s.kernel.active.data();
  in.active_end = s.kernel.active_end.data();
  in.alpha = av.alpha;
  in.beta = av.beta;
  in.eta2 = av.eta * av.eta;
  in.as_scale = 1.0 / s.kernel_at_spacing_unit;
  const double n_as = s.options.artificial_stress.exponent;
  in.as_exponent = n_as;
  in.as_onset = s.options.artificial_stress.onset == ArtificialStressOnset::Closer ? 1.0 : 0.0;
  const int as_mode = !use_as ? 0 : n_as == 4.0 ? 1 : 2;

  // Half list: each pair (j, k > j) is computed once and its equal-and-opposite force
  // applied to both particles, so momentum balance holds pair by pair. The rows' sums
  // (sph/row_accumulator.hpp) depend only on the thread count, never on scheduling.
  const int threads = ThreadTeam::get().size();
  RowAccumulator& sums = s.scratch_rows;
  auto pairs = per_row ? (as_mode == 1   ? force_pairs<D, 1, true>
                          : as_mode == 2 ? force_pairs<D, 2, true>
                                         : force_pairs<D, 0, true>)
                       : (as_mode == 1   ? force_pairs<D, 1, false>
                          : as_mode == 2 ? force_pairs<D, 2, false>
                                         : force_pairs<D, 0, false>);
  pairs(s, in, sums, threads);

  // A streaming loop (sph/parallel.hpp).
  const double dt = s.dt;
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      const double* b = sums.row(j);
      const double visc = b[D], art = b[D + 1];
      for (int d = 0; d < D; ++d) a[j][d] = b[d];
      heat[j] = visc;
      e[j] += dt * (visc + art);
      wv[j] += dt * visc;
      if (as_work) as_work[j] -= dt * art;  // the counterpart heats by -(its work on the motion)
    }
  });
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
  complete_lower_entries(list, s.kernel);
  std::vector<double> zeta(p.size()), rate(n);
  // Ghost rows carry their parent's velocity gradient (copied by refresh_ghosts).
  for (int j = 0; j < p.size(); ++j) zeta[j] = g1 * h[j] * c[j] + g2 * h[j] * h[j] * std::abs(grad[j].trace());
  parallel_blocks(n, streaming_parallel_min(), [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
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
  });
  for (int j = 0; j < n; ++j) e[j] += s.dt * rate[j];
}

#define THERMOSPH_INSTANTIATE(D)                       \
  template void compute_forces<D>(MechanicsState<D>&); \
  template void artificial_heat_flux<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
