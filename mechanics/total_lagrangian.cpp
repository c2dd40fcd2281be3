// Total-Lagrangian SPH: reference configuration, deformation gradient, Piola forces.
// Equations and sign conventions: mechanics/total_lagrangian.hpp.
#include "mechanics/total_lagrangian.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mechanics/passes.hpp"
#include "sph/parallel.hpp"

namespace thermosph {

template <int D>
void build_reference_configuration(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const int n = p.real_count();
  const auto& x0 = p.template get<Field::ReferencePosition>();
  const auto& m = p.template get<Field::Mass>();
  const auto& h = p.template get<Field::SmoothingLength>();
  const auto& body = p.template get<Field::BodyId>();
  const auto& id = p.template get<Field::ParticleId>();
  // At t = 0 (or restored from a checkpoint, where Density has moved on) the reference
  // density is the material's: the scene starts every body at rho0. h stays h0 (the
  // kernel's, in X) throughout.
  ref.density.resize(n);
  ref.volume.resize(n);
  ref.smoothing_length.resize(n);
  ref.hourglass_modulus.resize(n);
  double h_max = 0.0;
  for (int j = 0; j < n; ++j) {
    const Material& mat = s.materials[s.bodies[body[j]].material];
    ref.density[j] = mat.density;
    ref.volume[j] = m[j] / mat.density;
    ref.smoothing_length[j] = h[j];
    ref.hourglass_modulus[j] = s.options.total_lagrangian.hourglass * mat.youngs_modulus;
    h_max = std::max(h_max, ref.smoothing_length[j]);
  }
  const double support = with_kernel<D>(s.options.kernel, [](auto k) { return decltype(k)::support; });
  // All pairs within the support, then only those of the same body: bodies meet through
  // walls (and contact, not in this formulation), never through the reference sums.
  NeighbourList all;
  build_neighbour_list<D>(x0, n, support * h_max, all);
  NeighbourList& list = ref.list;
  list.offsets.assign(n + 1, 0);
  list.neighbours.clear();
  for (int j = 0; j < n; ++j) {
    for (int e = all.begin(j); e < all.end(j); ++e) {
      const int k = all.neighbours[e];
      const double r = (x0[j] - x0[k]).norm();
      if (body[k] == body[j] && r < support * 0.5 * (ref.smoothing_length[j] + ref.smoothing_length[k]))
        list.neighbours.push_back(k);
    }
    list.offsets[j + 1] = static_cast<int>(list.neighbours.size());
  }
  list.radius = support * h_max;
  ++list.version;
  index_half_list(list);
  const std::size_t entries = list.entries();
  ref.grad_w.resize(entries);
  ref.w.resize(entries);
  ref.dw_dr.resize(entries);
  ref.shape_inverse.resize(n);
  ref.piola_weighted.resize(n);
  ref.step_length.assign(n, 0.0);
  for (int j = 0; j < n; ++j) ref.step_length[j] = ref.smoothing_length[j];
  int singular = -1;
  with_kernel<D>(s.options.kernel, [&](auto k) {
    using K = decltype(k);
    for (int j = 0; j < n; ++j) {
      Mat<D> shape = Mat<D>::Zero();
      for (int e = list.begin(j); e < list.end(j); ++e) {
        const int q = list.neighbours[e];
        const Vec<D> r = x0[j] - x0[q];
        const double dist = r.norm(), hbar = 0.5 * (ref.smoothing_length[j] + ref.smoothing_length[q]);
        ref.w[e] = K::w(dist, hbar);
        ref.dw_dr[e] = K::dw_dr(dist, hbar);
        ref.grad_w[e] = (ref.dw_dr[e] / dist) * r;
        shape -= ref.volume[q] * r * ref.grad_w[e].transpose();  // (X_k - X_j) (x) grad_j W_jk
      }
      // A full lattice gives M = I; a free surface about 1/2 along its normal. A row with
      // fewer than D independent neighbour directions has no deformation gradient.
      if (!(std::abs(shape.determinant()) > 1e-3) && singular < 0) singular = j;
      ref.shape_inverse[j] = shape.inverse();
    }
  });
  if (singular >= 0) {
    std::ostringstream msg;
    msg << "total Lagrangian: particle id " << id[singular] << " (body '" << s.bodies[body[singular]].name
        << "', X = " << x0[singular].transpose()
        << " m) has too few reference neighbours for a deformation gradient (|det M| <= 1e-3); "
           "a body needs at least two particles across in every direction";
    throw std::runtime_error(msg.str());
  }
  ref.built = true;
}

namespace {

/// Smallest singular value of F (sqrt of the smallest eigenvalue of F^T F).
template <int D>
double smallest_stretch(const Mat<D>& f) {
  const Mat<D> c = f.transpose() * f;
  if constexpr (D == 2) {
    const double half_trace = 0.5 * c.trace(), det = c.determinant();
    const double disc = std::sqrt(std::max(half_trace * half_trace - det, 0.0));
    return std::sqrt(std::max(half_trace - disc, 0.0));
  } else {
    Eigen::SelfAdjointEigenSolver<Mat<D>> eig;
    eig.computeDirect(c, Eigen::EigenvaluesOnly);
    return std::sqrt(std::max(eig.eigenvalues()(0), 0.0));
  }
}

}  // namespace

template <int D>
void total_lagrangian_deformation(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const auto& list = ref.list;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& v = p.template get<Field::Velocity>();
  auto& F = p.template get<Field::DeformationGradient>();
  auto& L = p.template get<Field::VelocityGradient>();
  auto& rho = p.template get<Field::Density>();
  auto& step_length = s.reference.step_length;
#pragma omp parallel for schedule(static) if (n > local_update_parallel_min())
  for (int j = 0; j < n; ++j) {
    Mat<D> f_sum = Mat<D>::Zero(), g_sum = Mat<D>::Zero();
    for (int e = list.begin(j); e < list.end(j); ++e) {
      const int k = list.neighbours[e];
      const double vk = ref.volume[k];
      const Vec<D>& g = ref.grad_w[e];
      f_sum.noalias() += (vk * (x[k] - x[j])) * g.transpose();
      g_sum.noalias() += (vk * (v[k] - v[j])) * g.transpose();
    }
    const Mat<D> fj = f_sum * ref.shape_inverse[j];
    const Mat<D> fdot = g_sum * ref.shape_inverse[j];
    F[j] = fj;
    const double jac = fj.determinant();
    // det F <= 0 (a particle turned inside out) gives rho <= 0 or inf: check_health stops
    // the run there with the particle; no inverse is taken of a singular F.
    L[j] = jac > 0.0 ? Mat<D>(fdot * fj.inverse()) : Mat<D>::Zero();
    rho[j] = ref.density[j] / jac;
    step_length[j] = ref.smoothing_length[j] * smallest_stretch<D>(fj);
  }
}

template <int D>
void total_lagrangian_forces(MechanicsState<D>& s) {
  auto& p = s.particles;
  auto& ref = s.reference;
  const auto& list = ref.list;
  const int n = p.real_count();
  const auto& x = p.template get<Field::Position>();
  const auto& x0 = p.template get<Field::ReferencePosition>();
  const auto& v = p.template get<Field::Velocity>();
  const auto& m = p.template get<Field::Mass>();
  const auto& rho = p.template get<Field::Density>();
  const auto& c = p.template get<Field::SoundSpeed>();
  const auto& pressure = p.template get<Field::Pressure>();
  const auto& S = p.template get<Field::DeviatoricStress>();
  const auto& F = p.template get<Field::DeformationGradient>();
  auto& a = p.template get<Field::Acceleration>();
  auto& heat = p.template get<Field::ViscousHeatingRate>();
  auto& wv = p.template get<Field::ViscousWork>();
  auto& whg = p.template get<Field::HourglassWork>();
  auto& e = p.template get<Field::InternalEnergy>();
  auto& power = p.template get<Field::WallPower>();
  auto& A = ref.piola_weighted;
  // Per row: A_j = V0_j P_j M_j^{-T}, P_j = det F_j sigma_j F_j^{-T} (sigma in the D x D plane).
#pragma omp parallel for schedule(static) if (n > local_update_parallel_min())
  for (int j = 0; j < n; ++j) {
    const Mat<D> sigma = S[j].template topLeftCorner<D, D>() - pressure[j] * Mat<D>::Identity();
    const double jac = F[j].determinant();
    const Mat<D> piola = jac > 0.0 ? Mat<D>(jac * sigma * F[j].inverse().transpose()) : Mat<D>::Zero();
    A[j] = ref.volume[j] * piola * ref.shape_inverse[j].transpose();
  }
  const ArtificialViscosity& av = s.options.viscosity;
  const double alpha = av.alpha, beta = av.beta, eta2 = av.eta * av.eta;
  // Per-row viscosity scales, as compute_forces takes them: g_j = f_j alpha_j / alpha with
  // the switch (f_j Balsara's factor or 1), f_j without; the pair takes (g_j + g_k)/2.
  const bool switched = av.switched(), per_row = switched || av.balsara;
  std::vector<double>& visc_g = s.scratch_viscosity_scale;
  visc_g.assign(per_row ? n : 0, 1.0);
  if (per_row) {
    const auto& grad = p.template get<Field::VelocityGradient>();
    const std::vector<double>* alpha_j = switched ? &p.template get<Field::ViscosityAlpha>() : nullptr;
    for (int j = 0; j < n; ++j) {
      const double f = av.balsara ? balsara_factor<D>(grad[j], c[j], ref.smoothing_length[j]) : 1.0;
      visc_g[j] = switched ? f * (*alpha_j)[j] / alpha : f;
    }
  }
  const double dt = s.dt;
  const bool hourglass = s.options.total_lagrangian.hourglass > 0.0;
#pragma omp parallel for schedule(static) if (n > local_update_parallel_min())
  for (int j = 0; j < n; ++j) {
    Vec<D> force = Vec<D>::Zero();
    double visc_heat = 0.0, hg_heat = 0.0;  // W per particle: the pair work, half to each side
    const double vj = ref.volume[j], mj = m[j], h0j = ref.smoothing_length[j];
    for (int e_ = list.begin(j); e_ < list.end(j); ++e_) {
      const int k = list.neighbours[e_];
      const Vec<D>& g = ref.grad_w[e_];
      const double vk = ref.volume[k];
      // Stress: V0_j V0_k (P_j M_j^{-T} + P_k M_k^{-T}) grad_j W_jk.
      force.noalias() += (vk * A[j] + vj * A[k]) * g;
      const Vec<D> d = x[k] - x[j];  // current separation, k from j
      const Vec<D> dv = v[k] - v[j];
      const double r2 = d.squaredNorm(), r = std::sqrt(r2);
      const Vec<D> unit = d / r;
      // Viscosity on closing pairs (v_jk . r_jk = dv . d < 0).
      const double hbar = 0.5 * (h0j + ref.smoothing_length[k]);
      const double mu = hbar * std::min(dv.dot(d), 0.0) / (r2 + eta2 * hbar * hbar);
      const double g_jk = per_row ? 0.5 * (visc_g[j] + visc_g[k]) : 1.0;
      const double pi = g_jk * (-alpha * 0.5 * (c[j] + c[k]) * mu + beta * mu * mu) / (0.5 * (rho[j] + rho[k]));
      const Vec<D> f_visc = (mj * m[k] * pi * ref.dw_dr[e_]) * unit;  // dW/dr < 0: apart
      visc_heat += 0.5 * f_visc.dot(dv);
      if (hourglass) {
        const Vec<D> gamma = 0.5 * (F[j] + F[k]) * (x0[k] - x0[j]) - d;  // predicted - actual
        const double r0sq = (x0[k] - x0[j]).squaredNorm();
        const double modulus = 0.5 * (ref.hourglass_modulus[j] + ref.hourglass_modulus[k]);
        const Vec<D> f_hg = (-modulus * vj * vk * ref.w[e_] / r0sq * gamma.dot(unit)) * unit;
        force += f_hg;
        hg_heat += 0.5 * f_hg.dot(dv);
      }
      force += f_visc;
    }
    a[j] = force / mj;
    heat[j] = visc_heat / mj;
    e[j] += dt * (visc_heat + hg_heat) / mj;
    wv[j] += dt * visc_heat / mj;
    whg[j] -= dt * hg_heat / mj;  // its work on the motion, taken from e (as the artificial stress's)
    power[j] = 0.0;               // the walls (repulsive) add theirs after this pass
  }
}

#define THERMOSPH_INSTANTIATE(D)                                      \
  template void build_reference_configuration<D>(MechanicsState<D>&); \
  template void total_lagrangian_deformation<D>(MechanicsState<D>&);  \
  template void total_lagrangian_forces<D>(MechanicsState<D>&);
THERMOSPH_INSTANTIATE(2)
THERMOSPH_INSTANTIATE(3)
#undef THERMOSPH_INSTANTIATE

}  // namespace thermosph
