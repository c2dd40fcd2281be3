#pragma once
// Timing of KLU on the Newton matrix I - gamma L of a conduction operator (for
// bench/): the first setup (symbolic analysis + numeric factorisation) and a
// numeric refactorisation with the same pattern.
#include "thermal/conduction_operator.hpp"

namespace thermosph {

struct KluTiming {
  double first_setup_s = 0.0;  ///< symbolic + numeric
  double refactor_s = 0.0;     ///< numeric only, same pattern
  double solve_s = 0.0;        ///< one forward/backward solve
};

/// `ordering`: KLU's fill-reducing ordering, 0 AMD (default), 1 COLAMD, 2 natural.
KluTiming time_klu(const SparseMatrixCsc& l, double gamma, int ordering = 0);

struct KrylovTiming {
  double solve_s = 0.0;  ///< one solve of (I - gamma L) x = b to the relative residual `tolerance`
  int iterations = 0;
};

/// Jacobi-preconditioned PCG (SUNDIALS) on I - gamma L, matrix-free (L applied as
/// a sparse product). L must be symmetric (one material, uniform m c).
KrylovTiming time_jacobi_pcg(const SparseMatrixCsc& l, double gamma, double tolerance);

}  // namespace thermosph
