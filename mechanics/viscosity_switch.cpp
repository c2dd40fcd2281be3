// Morris & Monaghan (1997) time-dependent artificial viscosity, with the bounded
// source of Rosswog et al. (2000); the equations are in mechanics/options.hpp.
#include <algorithm>
#include <cmath>
#include <limits>

#include "mechanics/passes.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
RowSweep viscosity_switch_sweep(MechanicsState<D>& s) {
  auto& p = s.particles;
  const Mat<D>* grad = p.template get<Field::VelocityGradient>().data();
  const double* h = p.template get<Field::SmoothingLength>().data();
  const double* c = p.template get<Field::SoundSpeed>().data();
  double* alpha = p.template get<Field::ViscosityAlpha>().data();
  const ArtificialViscosity& av = s.options.viscosity;
  const double alpha_max = av.alpha, alpha_min = av.alpha_min, decay = av.decay, dt = s.dt;
  // d alpha/dt = -(alpha - alpha_min) / tau + S (alpha_max - alpha), S = max(-div v, 0),
  // 1/tau = decay c / h, taken implicitly over the step (backward Euler):
  //   alpha' = (alpha + dt (alpha_min / tau + S alpha_max)) / (1 + dt (1/tau + S)),
  // stable for any dt and always inside [alpha_min, alpha_max] (a weighted mean of
  // alpha, alpha_min and alpha_max with non-negative weights).
  return {p.real_count(), streaming_parallel_min(), [=](int begin, int end) {
            const Mat<D>* __restrict grad_ = grad;
            const double* __restrict h_ = h, * __restrict c_ = c;
            double* __restrict alpha_ = alpha;
            for (int j = begin; j < end; ++j) {
              const double source = std::max(-grad_[j].trace(), 0.0);
              const double inv_tau = decay * c_[j] / h_[j];
              alpha_[j] =
                  (alpha_[j] + dt * (alpha_min * inv_tau + source * alpha_max)) / (1.0 + dt * (inv_tau + source));
            }
            return std::numeric_limits<double>::infinity();
          }};
}

template <int D>
void update_viscosity_switch(MechanicsState<D>& s) {
  sweep_least(viscosity_switch_sweep(s));
}

template <int D>
double balsara_factor(const Mat<D>& grad, double c, double h) {
  const double div = std::abs(grad.trace());
  double curl2 = 0.0;  // |curl v|^2 = sum over a < b of (L_ba - L_ab)^2
  for (int a = 0; a < D; ++a)
    for (int b = a + 1; b < D; ++b) curl2 += (grad(b, a) - grad(a, b)) * (grad(b, a) - grad(a, b));
  return div / (div + std::sqrt(curl2) + 1e-4 * c / h);
}

#define THERMOSPH_INSTANTIATE(D)                                   \
  template void update_viscosity_switch<D>(MechanicsState<D>&);    \
  template RowSweep viscosity_switch_sweep<D>(MechanicsState<D>&); \
  template double balsara_factor<D>(const Mat<D>&, double, double);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
