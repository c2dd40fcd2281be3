#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mechanics/passes.hpp"
#include "sph/errors.hpp"
#include "sph/parallel.hpp"
#include "sph/thread_team.hpp"

namespace thermosph {

template <int D>
RowSweep half_kick_sweep(MechanicsState<D>& s) {
  double* v = s.particles.template get<Field::Velocity>().data()->data();
  const double* a = s.particles.template get<Field::Acceleration>().data()->data();
  const double half = 0.5 * s.dt;
  // Raw pointers and dt by value, copied into __restrict locals (as compute_time_step):
  // through references to the vectors the loop reloaded their data pointers and dt after
  // every store, one row at a time.
  return {s.particles.real_count(), streaming_parallel_min(), [=](int begin, int end) {
            double* __restrict v_ = v;
            const double* __restrict a_ = a;
            const double half_ = half;
#pragma omp simd
            for (int i = begin * D; i < end * D; ++i) v_[i] += half_ * a_[i];
            return std::numeric_limits<double>::infinity();
          }};
}

template <int D>
void half_kick(MechanicsState<D>& s) {
  sweep_least(half_kick_sweep(s));
}

template <int D>
void xsph_velocity(MechanicsState<D>& s) {
  auto& p = s.particles;
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  auto& vx = p.template get<Field::XsphVelocity>();
  const auto& list = s.neighbours;
  const double eps = s.options.xsph_epsilon;
  const int n = p.real_count();
  complete_lower_entries(list, s.kernel);
  parallel_blocks(n, 0, [&](int begin, int end) {
    for (int j = begin; j < end; ++j) {
      Vec<D> corr = Vec<D>::Zero();
      for (int e = list.begin(j); e < list.end(j); ++e) {
        const int k = list.neighbours[e];
        corr += (m[k] * s.kernel.w[e] / (0.5 * (rho[j] + rho[k]))) * (v[k] - v[j]);
      }
      vx[j] = v[j] + eps * corr;
    }
  });
}

template <int D>
RowSweep drift_sweep(MechanicsState<D>& s) {
  double* x = s.particles.template get<Field::Position>().data()->data();
  const bool xsph = s.options.xsph_epsilon > 0.0;
  const double* v =
      (xsph ? s.particles.template get<Field::XsphVelocity>() : s.particles.template get<Field::Velocity>())
          .data()
          ->data();
  const double dt = s.dt;
  return {s.particles.real_count(), streaming_parallel_min(), [=](int begin, int end) {  // as half_kick
            double* __restrict x_ = x;
            const double* __restrict v_ = v;
            const double dt_ = dt;
#pragma omp simd
            for (int i = begin * D; i < end * D; ++i) x_[i] += dt_ * v_[i];
            return std::numeric_limits<double>::infinity();
          }};
}

template <int D>
void advance_clock(MechanicsState<D>& s, double) {
  s.time += s.dt;
  ++s.step;
}

template <int D>
void drift(MechanicsState<D>& s) {
  advance_clock(s, sweep_least(drift_sweep(s)));
}

namespace {
// The stable step of one particle: min(cfl h/(c + |v|), cfl_a sqrt(h/|a|)).
// From |v|^2 and |a|^2 (raw components, so the loop over particles vectorises; through
// Eigen's norm() it did not). |a| = 0 gives h/0 = inf and no limit: no branch.
struct StableStep {
  double cfl, cfl_acceleration;
  double operator()(double h, double c, double v2, double a2) const {
    return std::min(cfl * h / (c + std::sqrt(v2)), cfl_acceleration * std::sqrt(h / std::sqrt(a2)));
  }
};
}  // namespace

template <int D>
RowSweep time_step_sweep(MechanicsState<D>& s) {
  const auto& p = s.particles;
  const auto& v = p.template get<Field::Velocity>();
  const auto& a = p.template get<Field::Acceleration>();
  const auto& c = p.template get<Field::SoundSpeed>();
  const auto& h = p.template get<Field::SmoothingLength>();
  const int n = p.real_count();
  // A simd loop per block (below the threading threshold one block on the caller).
  const StableStep step{s.options.cfl, s.options.cfl_acceleration};
  const double* vd = v.data()->data();
  const double* ad = a.data()->data();
  // Total Lagrangian: h stays h0 (in X); the step takes h0 times F's smallest stretch.
  const bool total_lagrangian = s.options.formulation == Formulation::TotalLagrangian;
  if (total_lagrangian && static_cast<int>(s.reference.step_length.size()) < n)
    throw std::logic_error("compute_time_step: the total-Lagrangian reference is not built");
  const double* hd = total_lagrangian ? s.reference.step_length.data() : h.data();
  const double* cd = c.data();
  // The block's pointers copied into the block function (captured by value): read
  // through the enclosing frame, GCC ran this loop's scalar version (8.5 against 1.1 ns
  // per particle-step on 1 thread).
  return {n, streaming_parallel_min(), [=](int begin, int end) {
            const double* __restrict v_ = vd, * __restrict a_ = ad, * __restrict h_ = hd, * __restrict c_ = cd;
            const StableStep stable = step;
            double least = std::numeric_limits<double>::infinity();
#pragma omp simd reduction(min : least)
            for (int j = begin; j < end; ++j) {
              double v2 = 0.0, a2 = 0.0;
              for (int d = 0; d < D; ++d) {
                v2 += v_[j * D + d] * v_[j * D + d];
                a2 += a_[j * D + d] * a_[j * D + d];
              }
              least = std::min(least, stable(h_[j], c_[j], v2, a2));
            }
            return least;
          }};
}

template <int D>
void set_time_step(MechanicsState<D>& s, double least) {
  s.dt = least;  // min is order-independent: reproducible
}

template <int D>
void compute_time_step(MechanicsState<D>& s) {
  set_time_step(s, sweep_least(time_step_sweep(s)));
}

// The health scans: the common case without a branch per particle: 0 * value is 0 for
// every finite value and NaN for inf or NaN, so a sum of them is 0 only if all are
// finite; with each density inside its bounds too, nothing is wrong and the finish
// searches nothing. Threaded with the partition of every other pass: read by one thread,
// the other thread's rows (their stress above all) went to its cache as shared lines, and
// that thread's next stress update then waited on the invalidations (bar_wall, 2 threads:
// the stress update 23 -> 11 ns per particle-step, the scan 3.9 -> 2.1 ns). Below the
// threshold the block runs on the caller, without the team (with OpenMP, one loop with
// if (parallel : ...) still entered the runtime for a team of one: the time step 1.1 ->
// 2.7-3.6 ns per particle-step on 1 thread). Each block says 0 when all its rows are
// sound, -1 when any is not; the least is the verdict.
//
// Two scans: the material state (density, pressure, stress) right after the stress
// update, in its sweep (the rows' stress still in cache: at 1e6 particles a scan at the
// end of the step read it from memory again), and the motion (x, v) and dt at the end.
// Nothing changes rho, p or S between the two, so together they see the state the step
// ends with, and an unstable step still stops in that step.

template <int D>
RowSweep state_health_sweep(MechanicsState<D>& s) {
  const auto& p = s.particles;
  const double* rho = p.template get<Field::Density>().data();
  const double* pr = p.template get<Field::Pressure>().data();
  const double* S = p.template get<Field::DeviatoricStress>().data()->data();
  const int* body = p.template get<Field::BodyId>().data();
  const double ratio = s.options.max_density_ratio;
  std::vector<double> rho0_of_body(s.bodies.size());
  for (std::size_t b = 0; b < s.bodies.size(); ++b) rho0_of_body[b] = s.materials[s.bodies[b].material].density;
  return {p.real_count(), streaming_parallel_min(), [=, rho0_of_body = std::move(rho0_of_body)](int begin, int end) {
            const double *__restrict rho_ = rho, *__restrict pr_ = pr, *__restrict S_ = S,
                                     *__restrict rho0 = rho0_of_body.data();
            const int* __restrict body_ = body;
            const double ratio_ = ratio;
            double poison = 0.0;
            int outside = 0;
#pragma omp simd reduction(+ : poison, outside)
            for (int j = begin; j < end; ++j) {
              double sum = rho_[j] + pr_[j];
              for (int i = 0; i < 9; ++i) sum += S_[9 * j + i];
              poison += 0.0 * sum;
              const double ref = rho0[body_[j]];
              outside += (rho_[j] > ratio_ * ref) | (rho_[j] * ratio_ < ref);
            }
            return poison == 0.0 && outside == 0 ? 0.0 : -1.0;
          }};
}

namespace {
template <int D>
[[noreturn]] void throw_unstable(const MechanicsState<D>& s, int bad, const std::string& reason) {
  const auto& p = s.particles;
  std::ostringstream msg;
  msg << "unstable at step " << s.step << ", t = " << s.time << " s, particle id "
      << p.template get<Field::ParticleId>()[bad] << " (body '" << s.bodies[p.template get<Field::BodyId>()[bad]].name
      << "', x = " << p.template get<Field::Position>()[bad].transpose() << " m): " << reason;
  throw InstabilityError(msg.str(), s.step, s.time, p.template get<Field::ParticleId>()[bad]);
}
}  // namespace

template <int D>
void report_state_health(MechanicsState<D>& s, double verdict) {
  if (verdict == 0.0) return;
  const auto& p = s.particles;
  const auto& rho = p.template get<Field::Density>();
  const auto& pr = p.template get<Field::Pressure>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  const auto& body = p.template get<Field::BodyId>();
  for (int j = 0; j < p.real_count(); ++j) {
    const double rho0 = s.materials[s.bodies[body[j]].material].density;
    if (!std::isfinite(rho[j]) || !std::isfinite(pr[j]) || !S[j].allFinite())
      throw_unstable(s, j, "non-finite density or stress");
    if (rho[j] > s.options.max_density_ratio * rho0 || rho[j] * s.options.max_density_ratio < rho0) {
      std::ostringstream r;
      r << "density collapse: rho/rho0 = " << rho[j] / rho0 << " outside [1/" << s.options.max_density_ratio << ", "
        << s.options.max_density_ratio << "]";
      throw_unstable(s, j, r.str());
    }
  }
}

template <int D>
RowSweep health_sweep(MechanicsState<D>& s) {
  const auto& p = s.particles;
  const double* x = p.template get<Field::Position>().data()->data();
  const double* v = p.template get<Field::Velocity>().data()->data();
  return {p.real_count(), streaming_parallel_min(), [=](int begin, int end) {
            const double* __restrict x_ = x, * __restrict v_ = v;
            double poison = 0.0;
#pragma omp simd reduction(+ : poison)
            for (int j = begin; j < end; ++j) {
              double sum = 0.0;
              for (int a = 0; a < D; ++a) sum += x_[j * D + a] + v_[j * D + a];
              poison += 0.0 * sum;
            }
            return poison == 0.0 ? 0.0 : -1.0;
          }};
}

template <int D>
void report_health(MechanicsState<D>& s, double verdict) {
  if (verdict == 0.0 && s.dt >= s.options.dt_floor) return;
  const auto& p = s.particles;
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& id = p.template get<Field::ParticleId>();
  const int n = p.real_count();
  for (int j = 0; j < n; ++j)
    if (!x[j].allFinite() || !v[j].allFinite()) throw_unstable(s, j, "non-finite position or velocity");
  if (!(s.dt >= s.options.dt_floor)) {
    std::ostringstream msg;
    msg << "unstable at step " << s.step << ", t = " << s.time << " s: time step " << s.dt << " s fell below the floor "
        << s.options.dt_floor << " s";
    // Name the particle that limits dt.
    const auto& c = p.template get<Field::SoundSpeed>();
    const auto& h = p.template get<Field::SmoothingLength>();
    const auto& a = p.template get<Field::Acceleration>();
    int worst = 0;
    double worst_dt = std::numeric_limits<double>::infinity();
    const StableStep step{s.options.cfl, s.options.cfl_acceleration};
    for (int j = 0; j < n; ++j) {
      const double local = step(h[j], c[j], v[j].squaredNorm(), a[j].squaredNorm());
      if (local < worst_dt) {
        worst_dt = local;
        worst = j;
      }
    }
    msg << " (limited by particle id " << (n > 0 ? id[worst] : -1) << ")";
    throw InstabilityError(msg.str(), s.step, s.time, n > 0 ? id[worst] : -1);
  }
}

template <int D>
void check_health(MechanicsState<D>& s) {
  report_state_health(s, sweep_least(state_health_sweep(s)));
  report_health(s, sweep_least(health_sweep(s)));
}

#define THERMOSPH_INSTANTIATE(D)                                    \
  template void half_kick<D>(MechanicsState<D>&);                   \
  template void xsph_velocity<D>(MechanicsState<D>&);               \
  template void drift<D>(MechanicsState<D>&);                       \
  template void compute_time_step<D>(MechanicsState<D>&);           \
  template void check_health<D>(MechanicsState<D>&);                \
  template RowSweep half_kick_sweep<D>(MechanicsState<D>&);         \
  template RowSweep drift_sweep<D>(MechanicsState<D>&);             \
  template void advance_clock<D>(MechanicsState<D>&, double);       \
  template RowSweep time_step_sweep<D>(MechanicsState<D>&);         \
  template void set_time_step<D>(MechanicsState<D>&, double);       \
  template RowSweep health_sweep<D>(MechanicsState<D>&);            \
  template RowSweep state_health_sweep<D>(MechanicsState<D>&);      \
  template void report_state_health<D>(MechanicsState<D>&, double); \
  template void report_health<D>(MechanicsState<D>&, double);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
