#pragma once
// SPH particle approximations (digest section 1) on a prebuilt neighbour list:
//   <A>_j      = V_j A_j W_jj + sum_k V_k A_k W_jk               (V = m / rho)
//   <grad A>_j = sum_k V_k (A_k - A_j) grad_j W_jk                (difference form:
//                exact for constant fields on any particle set)
#include "sph/pair_kernel.hpp"

namespace thermosph {

template <int D>
std::vector<double> sph_interpolate(const std::vector<double>& value, const std::vector<double>& volume,
                                    const NeighbourList& list, const PairKernel<D>& kernel) {
  std::vector<double> out(list.rows());
  for (int j = 0; j < list.rows(); ++j) {
    double s = volume[j] * value[j] * kernel.w_self[j];
    for (int e = list.begin(j); e < list.end(j); ++e)
      s += volume[list.neighbours[e]] * value[list.neighbours[e]] * kernel.w[e];
    out[j] = s;
  }
  return out;
}

template <int D>
Array<Vec<D>> sph_gradient(const std::vector<double>& value, const std::vector<double>& volume,
                           const NeighbourList& list, const PairKernel<D>& kernel) {
  Array<Vec<D>> out(list.rows(), Vec<D>::Zero());
  for (int j = 0; j < list.rows(); ++j)
    for (int e = list.begin(j); e < list.end(j); ++e) {
      const int k = list.neighbours[e];
      out[j] += volume[k] * (value[k] - value[j]) * kernel.grad_w[e];
    }
  return out;
}

}  // namespace thermosph
