#pragma once
// The SPH heat-conduction operator as a sparse matrix (digest section 4; Brookshaw
// 1985; Cleary & Monaghan 1999):
//
//   dT_j/dt = 1/c_j sum_k m_k/(rho_j rho_k) kbar_jk (T_j - T_k) F_jk + s_j/c_j,
//   F_jk = r_jk . grad_j W_jk / (r_jk^2 + eta^2)  (<= 0),  eta = eta_factor hbar,
//   kbar_jk = 4 k_j k_k/(k_j + k_k) (harmonic, default) or k_j + k_k (arithmetic),
//
// written T' = L T + b. With a_jk = m_k kbar F /(c_j rho_j rho_k) <= 0 the rows are
// L_jj = sum_k a_jk, L_jk = -a_jk: an M-matrix, and the pairwise form conserves
// sum_j m_j c_j T_j exactly when no boundary adds flux (m_j c_j a_jk is symmetric).
//
// Boundary conditions change rows (see ThermalBoundary): fixed-temperature
// particles get an empty row; mirror (ghost) walls add T_g = 2 T_wall - T_parent
// (second-order Dirichlet) or T_g = T_parent (insulated), and where two walls meet,
// the doubly mirrored particle with the composed rule; convection h (T - T_inf)
// and a prescribed flux act on a surface particle's row and b through its surface
// length (per unit depth in 2D). Ghost rows carry their parent's h (positions and h
// arrays span all rows); mass, density, conductivity and heat of a ghost are read
// from its parent.
//
// The matrix is CSC (column-major, 64-bit indices) with the pattern of the
// neighbour list plus the diagonal; the pattern is rebuilt only when the
// neighbour list's version changes, otherwise only values are refreshed.
#include <Eigen/SparseCore>
#include <cstdint>
#include <vector>

#include "sph/neighbour_list.hpp"
#include "sph/pair_kernel.hpp"

namespace thermosph {

enum class ConductivityMean { Harmonic, Arithmetic };

/// A planar thermal wall realised by mirror (ghost) particles. Dirichlet:
/// T_g = 2 T_wall - T_parent (antisymmetric, second order, the wall temperature
/// holds on the plane). Insulated: T_g = T_parent (symmetric, zero flux).
template <int D>
struct ThermalWall {
  Vec<D> point = Vec<D>::Zero();
  Vec<D> normal = Vec<D>::Zero();  ///< unit, into the material
  double temperature = 0.0;        ///< K (Dirichlet)
  bool insulated = false;
};

/// Per-particle boundary data of the conduction problem.
struct ThermalBoundary {
  std::vector<unsigned char> fixed;      ///< 1: temperature held (Dirichlet particle)
  std::vector<double> convection_h;      ///< h, W/m^2/K, 0 where none
  std::vector<double> convection_t_inf;  ///< ambient temperature, K
  std::vector<double> flux;              ///< prescribed flux into the body, W/m^2
  std::vector<double> surface_length;    ///< boundary length (2D, per depth) or area carried, m^(D-1)
  void resize(int n) {
    fixed.assign(n, 0);
    convection_h.assign(n, 0.0);
    convection_t_inf.assign(n, 0.0);
    flux.assign(n, 0.0);
    surface_length.assign(n, 0.0);
  }
};

using SparseMatrixCsc = Eigen::SparseMatrix<double, Eigen::ColMajor, std::int64_t>;
using SparseMatrixCsr32 = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;

/// From this many unknowns the heat path's row loops (L T + b, J v, the AMG cycle,
/// CVODE's vectors) run on OpenMP threads: below it a fork/join costs more than the loop.
constexpr int kThreadedHeatRows = 20'000;

template <int D>
class ConductionOperator {
 public:
  struct Inputs {
    const Array<Vec<D>>* position = nullptr;  ///< all rows (ghost rows of a mirror wall included)
    const std::vector<double>* mass = nullptr;
    const std::vector<double>* density = nullptr;
    const std::vector<double>* smoothing_length = nullptr;
    const std::vector<double>* conductivity = nullptr;   ///< W/m/K
    const std::vector<double>* specific_heat = nullptr;  ///< J/kg/K
    const std::vector<double>* source = nullptr;         ///< specific heat source s, W/kg (optional)
    const std::vector<int>* ghost_parent = nullptr;      ///< for rows >= n: the mirrored particle
    /// Ghost temperature T_g = sign T_parent + offset (mirror through a Dirichlet
    /// wall: -1, 2 T_w; insulated: +1, 0; through two walls at a corner: composed).
    const std::vector<double>* ghost_sign = nullptr;
    const std::vector<double>* ghost_offset = nullptr;
    const ThermalBoundary* boundary = nullptr;
    /// Per neighbour entry: 0 where the pair does not conduct (two bodies out of
    /// contact). Must be symmetric (entry (j,k) equals entry (k,j)). Optional.
    const std::vector<unsigned char>* pair_active = nullptr;
    /// Axisymmetric (r, z) rows, optional: r of each row (a ghost row: its parent's).
    /// With planar masses m = M / (2 pi r) the ring's heat balance
    ///   M_j c_j dT_j/dt = sum_k 2 pi rbar_jk G_jk (T_k - T_j),  rbar_jk = (r_j + r_k)/2,
    /// G_jk the planar pair conductance, is conservative (the pair term is symmetric);
    /// per unit planar heat capacity that is the planar a_jk times rbar_jk / r_j.
    const std::vector<double>* ring_radius = nullptr;
  };

  /// `normalise`: scale each pair by 2/(n_j + n_k), n_j = -(1/D) sum_k V_k r_jk^2 F_jk
  /// the discrete second moment of row j (1 for the exact kernel integral without
  /// eta). On a lattice the raw form has an O(1) bias (eta and the lattice sum,
  /// 1-2% at h = 1.3 dx) that stops convergence; normalised, the operator is exact
  /// for quadratics in the interior and the error falls as dx^2. The pair factor is
  /// symmetric, so conservation is unchanged.
  ConductionOperator(ConductivityMean mean, double eta_factor, bool normalise = true)
      : mean_(mean), eta_factor_(eta_factor), normalise_(normalise) {}

  /// n_j of the last assembly (1 where not normalised).
  const std::vector<double>& second_moment() const { return moment_; }

  /// Assemble L and b for the real rows of `list` (its rows are the unknowns).
  void assemble(const NeighbourList& list, const PairKernel<D>& kernel, const Inputs& in);

  const SparseMatrixCsc& matrix() const { return matrix_; }
  const std::vector<double>& constant() const { return b_; }
  /// True if the last assemble rebuilt the sparsity pattern.
  bool pattern_changed() const { return pattern_changed_; }
  std::uint64_t pattern_version() const { return version_; }
  /// Counts assemblies (1 after the first): the values changed since a version was seen.
  std::uint64_t values_version() const { return values_version_; }
  /// A replacement operator (new particles) continues its predecessor's count, so a
  /// values version is never reused by different values (callers cache by it).
  void continue_values_versions(const ConductionOperator& previous) { values_version_ = previous.values_version_; }

  /// f = L T + b. From 20 000 rows, the second product on the same values onwards
  /// runs on all threads as a row gather over a CSR copy of L (built once per values
  /// version); a first product, or values that change at every product
  /// (temperature-dependent coefficients), use the serial CSC product. Not safe to
  /// call from two threads at once (it keeps that copy).
  void apply(const double* temperature, double* rate) const;

  /// Upper bound of the spectral radius of L (Gershgorin), 1/s: the explicit
  /// (forward Euler) stability limit is dt < 2 / this.
  double spectral_bound() const;

 private:
  void build_pattern(const NeighbourList& list);
  ConductivityMean mean_;
  double eta_factor_;
  bool normalise_ = true;
  std::vector<double> moment_;
  SparseMatrixCsc matrix_;
  std::vector<double> b_;
  std::vector<std::int64_t> diagonal_;  ///< CSC position of (j, j)
  std::uint64_t version_ = ~std::uint64_t(0);
  std::uint64_t values_version_ = 0;
  bool pattern_changed_ = false;
  // CSR copy of L for the threaded product (apply), for values version csr_version_.
  mutable std::uint64_t csr_version_ = 0, last_apply_version_ = 0;
  mutable SparseMatrixCsr32 csr_;
};

/// Particles of a regular block whose kernel neighbourhood is cut by a free
/// surface: |sum_k V_k grad_j W_jk| above `threshold` / h (0 in the interior).
template <int D>
std::vector<unsigned char> detect_surface(const NeighbourList& list, const PairKernel<D>& kernel,
                                          const std::vector<double>& volume, const std::vector<double>& h,
                                          double threshold = 0.25);

}  // namespace thermosph
