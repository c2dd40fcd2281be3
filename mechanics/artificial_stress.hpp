#pragma once
// Monaghan (2000) / Gray, Monaghan & Swift (2001) artificial stress of one particle.
#include <Eigen/Eigenvalues>
#include <cmath>

#include "sph/vec.hpp"

namespace thermosph {

// Monaghan (2000) artificial stress for one particle: rotate sigma to principal
// axes, R'_aa = -eps sigma'_aa / rho^2 where sigma'_aa > 0 (tension), rotate back.
template <int D>
inline Mat<D> artificial_stress_of(const Mat<D>& sigma, double rho, double epsilon) {
  if constexpr (D == 2) {
    // Closed form without trigonometry: principal stresses s1 >= s2 and the
    // spectral projectors P1 = (sigma - s2 I)/(s1 - s2), P2 = I - P1, so that
    // R = k (max(s1,0) P1 + max(s2,0) P2), k = -eps/rho^2.
    const double sxx = sigma(0, 0), syy = sigma(1, 1), sxy = sigma(0, 1);
    const double mean = 0.5 * (sxx + syy), radius = std::sqrt(0.25 * (sxx - syy) * (sxx - syy) + sxy * sxy);
    const double s1 = mean + radius, s2 = mean - radius;
    if (s1 <= 0.0) return Mat<D>::Zero();  // both principal stresses compressive
    const double k = -epsilon / (rho * rho);
    const double t1 = k * s1, t2 = s2 > 0.0 ? k * s2 : 0.0;
    if (radius <= 1e-12 * std::abs(mean)) return t1 * Mat<D>::Identity();  // isotropic: P1 undefined
    const Mat<D> p1 = (sigma - s2 * Mat<D>::Identity()) / (2.0 * radius);
    return t2 * Mat<D>::Identity() + (t1 - t2) * p1;
  } else {
    Eigen::SelfAdjointEigenSolver<Mat<D>> eig;
    eig.computeDirect(sigma);  // closed-form 3x3 path
    Vec<D> rp = Vec<D>::Zero();
    for (int a = 0; a < D; ++a)
      if (eig.eigenvalues()[a] > 0.0) rp[a] = -epsilon * eig.eigenvalues()[a] / (rho * rho);
    return eig.eigenvectors() * rp.asDiagonal() * eig.eigenvectors().transpose();
  }
}

}  // namespace thermosph
