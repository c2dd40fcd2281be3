#pragma once
// Small fixed-size linear-algebra types shared by all physics, templated on the
// spatial dimension D (1, 2 or 3). SI units throughout.
#include <Eigen/Core>
#include <Eigen/Dense>
#include <array>
#include <vector>

namespace thermosph {

template <int D>
using Vec = Eigen::Matrix<double, D, 1>;
template <int D>
using Mat = Eigen::Matrix<double, D, D>;
/// Full 3x3 tensor: stresses live in 3D even in 2D plane strain (s_zz != 0).
using Mat3 = Eigen::Matrix3d;

/// Contiguous array of fixed-size Eigen objects (aligned allocator for the
/// vectorisable sizes).
template <class T>
using Array = std::vector<T, Eigen::aligned_allocator<T>>;

/// Embed a DxD tensor in the top-left block of a 3x3 tensor (zeros elsewhere).
template <int D>
inline Mat3 embed3(const Mat<D>& a) {
  Mat3 out = Mat3::Zero();
  out.template topLeftCorner<D, D>() = a;
  return out;
}

/// The first D components of a 3-component array (scene files keep 3 for every vector).
template <int D>
inline Vec<D> head_of(const std::array<double, 3>& a) {
  Vec<D> v;
  for (int d = 0; d < D; ++d) v[d] = a[d];
  return v;
}

/// The mirror image of x in the plane through `point` with unit normal n:
/// x - 2 ((x - point) . n) n (wall ghosts, thermal mirrors, mirrored shape measures).
template <int D>
inline Vec<D> mirror_in_plane(const Vec<D>& x, const Vec<D>& point, const Vec<D>& n) {
  return x - 2.0 * (x - point).dot(n) * n;
}

}  // namespace thermosph
