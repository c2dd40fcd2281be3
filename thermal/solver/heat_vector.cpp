#include "thermal/solver/heat_vector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

namespace thermosph {

namespace {

// Entries per partial sum: the block sums are added in block order, which fixes the
// rounding of every reduction independently of the thread count.
constexpr sunindextype kBlock = 2048;

struct Content {
  sunindextype length = 0;
  double* data = nullptr;   ///< what the operations read and write (N_VSetArrayPointer may replace it)
  double* owned = nullptr;  ///< the buffer this vector allocated, freed with it
};

Content& content(N_Vector v) { return *static_cast<Content*>(v->content); }
double* data(N_Vector v) { return content(v).data; }
sunindextype length(N_Vector v) { return content(v).length; }
bool threaded(sunindextype n) { return n >= kThreadedVectorLength; }

double* allocate(sunindextype n) {
  const std::size_t bytes = std::max<std::size_t>(64, (static_cast<std::size_t>(n) * sizeof(double) + 63) / 64 * 64);
  return static_cast<double*>(std::aligned_alloc(64, bytes));
}

// out_j = f(j) for each j (f writes; elementwise, so z may alias x or y).
// Each thread runs its own copy of f: a closure reached through a reference is
// memory the loop's stores might alias, so GCC reloads the captured pointers and,
// told `simd`, vectorises with gathers and scatters (measured: a 1e6-entry linear
// sum 1.2 ms instead of 0.35 ms); a private copy is kept in registers.
template <class F>
void for_each_entry(sunindextype n, const F& f) {
#pragma omp parallel if (threaded(n))
  {
    const F local = f;
#pragma omp for simd schedule(static)
    for (sunindextype j = 0; j < n; ++j) local(j);
  }
}

// sum_j term(j), in fixed blocks (see kBlock).
template <class F>
double block_sum(sunindextype n, const F& term) {
  const sunindextype blocks = (n + kBlock - 1) / kBlock;
  thread_local std::vector<double> partial;
  if (static_cast<sunindextype>(partial.size()) < blocks) partial.resize(blocks);
  double* sums = partial.data();  // the calling thread's buffer, shared with the team below
#pragma omp parallel if (threaded(n))
  {
    const F local = term;  // registers, not a reference (see for_each_entry)
#pragma omp for schedule(static)
    for (sunindextype b = 0; b < blocks; ++b) {
      const sunindextype begin = b * kBlock, end = std::min(n, begin + kBlock);
      double s = 0.0;
#pragma omp simd reduction(+ : s)
      for (sunindextype j = begin; j < end; ++j) s += local(j);
      sums[b] = s;
    }
  }
  double total = 0.0;
  for (sunindextype b = 0; b < blocks; ++b) total += sums[b];
  return total;
}

// Number of j with test(j) true (exact in any order).
template <class F>
sunindextype count_if(sunindextype n, const F& test) {
  sunindextype count = 0;
#pragma omp parallel reduction(+ : count) if (threaded(n))
  {
    const F local = test;  // registers, not a reference (see for_each_entry)
#pragma omp for simd schedule(static)
    for (sunindextype j = 0; j < n; ++j) count += local(j) ? 1 : 0;
  }
  return count;
}

// ---- constructors, destructor, utilities ------------------------------------

N_Vector_ID get_id(N_Vector) { return SUNDIALS_NVEC_CUSTOM; }

void destroy(N_Vector v) {
  if (!v) return;
  if (v->content) {
    std::free(content(v).owned);
    delete static_cast<Content*>(v->content);
    v->content = nullptr;
  }
  N_VFreeEmpty(v);
}

N_Vector clone_empty(N_Vector w) {
  if (!w) return nullptr;
  N_Vector v = N_VNewEmpty(w->sunctx);
  if (!v) return nullptr;
  if (N_VCopyOps(w, v) != 0) {
    N_VFreeEmpty(v);
    return nullptr;
  }
  auto* c = new (std::nothrow) Content;
  if (!c) {
    N_VFreeEmpty(v);
    return nullptr;
  }
  c->length = length(w);
  v->content = c;
  return v;
}

N_Vector clone(N_Vector w) {
  N_Vector v = clone_empty(w);
  if (!v) return nullptr;
  Content& c = content(v);
  c.owned = c.data = allocate(c.length);
  if (!c.data) {
    destroy(v);
    return nullptr;
  }
  return v;
}

void space(N_Vector v, sunindextype* real_words, sunindextype* integer_words) {
  *real_words = length(v);
  *integer_words = 1;
}
double* get_array(N_Vector v) { return data(v); }
void set_array(double* values, N_Vector v) { content(v).data = values; }
sunindextype get_length(N_Vector v) { return length(v); }

// ---- standard operations (SUNDIALS 6 NVECTOR definitions) ------------------

// z = a x + b y
void linear_sum(double a, N_Vector x, double b, N_Vector y, N_Vector z) {
  const double *xx = data(x), *yy = data(y);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = a * xx[j] + b * yy[j]; });
}
void set_constant(double c, N_Vector z) {
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = c; });
}
void product(N_Vector x, N_Vector y, N_Vector z) {
  const double *xx = data(x), *yy = data(y);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = xx[j] * yy[j]; });
}
void quotient(N_Vector x, N_Vector y, N_Vector z) {
  const double *xx = data(x), *yy = data(y);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = xx[j] / yy[j]; });
}
void scale(double c, N_Vector x, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = c * xx[j]; });
}
void absolute(N_Vector x, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = std::fabs(xx[j]); });
}
void inverse(N_Vector x, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = 1.0 / xx[j]; });
}
void add_constant(N_Vector x, double b, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = xx[j] + b; });
}
double dot(N_Vector x, N_Vector y) {
  const double *xx = data(x), *yy = data(y);
  return block_sum(length(x), [=](sunindextype j) { return xx[j] * yy[j]; });
}
double max_norm(N_Vector x) {
  const double* xx = data(x);
  const sunindextype n = length(x);
  double m = 0.0;
#pragma omp parallel for simd schedule(static) reduction(max : m) if (threaded(n))
  for (sunindextype j = 0; j < n; ++j) m = std::fmax(m, std::fabs(xx[j]));  // fmax/fmin: no reference, no gather
  return m;
}
// sqrt(sum_i (x_i w_i)^2 / n)
double wrms_norm(N_Vector x, N_Vector w) {
  const double *xx = data(x), *ww = data(w);
  const sunindextype n = length(x);
  const double s = block_sum(n, [=](sunindextype j) {
    const double p = xx[j] * ww[j];
    return p * p;
  });
  return std::sqrt(s / static_cast<double>(n));
}
// sqrt(sum_{id_i > 0} (x_i w_i)^2 / n)
double wrms_norm_mask(N_Vector x, N_Vector w, N_Vector id) {
  const double *xx = data(x), *ww = data(w), *mask = data(id);
  const sunindextype n = length(x);
  const double s = block_sum(n, [=](sunindextype j) {
    const double p = xx[j] * ww[j];
    return mask[j] > 0.0 ? p * p : 0.0;
  });
  return std::sqrt(s / static_cast<double>(n));
}
double minimum(N_Vector x) {
  const double* xx = data(x);
  const sunindextype n = length(x);
  double m = std::numeric_limits<double>::max();
#pragma omp parallel for simd schedule(static) reduction(min : m) if (threaded(n))
  for (sunindextype j = 0; j < n; ++j) m = std::fmin(m, xx[j]);
  return m;
}
// sqrt(sum_i (x_i w_i)^2)
double weighted_l2_norm(N_Vector x, N_Vector w) {
  const double *xx = data(x), *ww = data(w);
  return std::sqrt(block_sum(length(x), [=](sunindextype j) {
    const double p = xx[j] * ww[j];
    return p * p;
  }));
}
double l1_norm(N_Vector x) {
  const double* xx = data(x);
  return block_sum(length(x), [=](sunindextype j) { return std::fabs(xx[j]); });
}
// z_i = 1 if |x_i| >= c, else 0
void compare(double c, N_Vector x, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  for_each_entry(length(z), [=](sunindextype j) { zz[j] = std::fabs(xx[j]) >= c ? 1.0 : 0.0; });
}
// z_i = 1 / x_i where x_i != 0; false if some x_i == 0 (those z_i untouched)
booleantype inverse_test(N_Vector x, N_Vector z) {
  const double* xx = data(x);
  double* zz = data(z);
  const sunindextype n = length(x);
  const sunindextype zeros = count_if(n, [=](sunindextype j) { return xx[j] == 0.0; });
  for_each_entry(n, [=](sunindextype j) {
    if (xx[j] != 0.0) zz[j] = 1.0 / xx[j];
  });
  return zeros == 0 ? SUNTRUE : SUNFALSE;
}
// m_i = 1 where x_i violates constraint c_i (2: x > 0, 1: x >= 0, -1: x <= 0,
// -2: x < 0, 0: none), else 0; true when no constraint is violated.
booleantype constraint_mask(N_Vector c, N_Vector x, N_Vector m) {
  const double *cc = data(c), *xx = data(x);
  double* mm = data(m);
  const sunindextype n = length(x);
  for_each_entry(n, [=](sunindextype j) {
    const double a = std::fabs(cc[j]), p = xx[j] * cc[j];
    const bool violated = (a > 1.5 && p <= 0.0) || (a > 0.5 && p < 0.0);
    mm[j] = violated ? 1.0 : 0.0;
  });
  const sunindextype violations = count_if(n, [=](sunindextype j) { return mm[j] > 0.0; });
  return violations == 0 ? SUNTRUE : SUNFALSE;
}
// min over denom_i != 0 of num_i / denom_i; the largest double if there is none
double min_quotient(N_Vector num, N_Vector denom) {
  const double *nn = data(num), *dd = data(denom);
  const sunindextype n = length(num);
  double m = std::numeric_limits<double>::max();
#pragma omp parallel for simd schedule(static) reduction(min : m) if (threaded(n))
  for (sunindextype j = 0; j < n; ++j) {
    const bool nonzero = dd[j] != 0.0;
    const double q = nn[j] / (nonzero ? dd[j] : 1.0);
    m = std::fmin(m, nonzero ? q : std::numeric_limits<double>::max());
  }
  return m;
}

// ---- fused operations --------------------------------------------------------

// z_j = [z_j +] sum_{i < K} c_i x_i,j : K of the vectors in one pass over memory.
template <int K, bool Accumulate>
void combine(sunindextype n, double* z, const double* c, const double* const* x) {
  double coefficient[K];
  const double* vector[K];
  for (int i = 0; i < K; ++i) {
    coefficient[i] = c[i];
    vector[i] = x[i];
  }
  for_each_entry(n, [=](sunindextype j) {  // copies of the arrays: see for_each_entry
    double s = Accumulate ? z[j] : 0.0;
    for (int i = 0; i < K; ++i) s += coefficient[i] * vector[i][j];
    z[j] = s;
  });
}
void combine_group(int k, bool accumulate, sunindextype n, double* z, const double* c, const double* const* x) {
  switch (k * 2 + (accumulate ? 1 : 0)) {
    case 2:
      return combine<1, false>(n, z, c, x);
    case 3:
      return combine<1, true>(n, z, c, x);
    case 4:
      return combine<2, false>(n, z, c, x);
    case 5:
      return combine<2, true>(n, z, c, x);
    case 6:
      return combine<3, false>(n, z, c, x);
    case 7:
      return combine<3, true>(n, z, c, x);
    case 8:
      return combine<4, false>(n, z, c, x);
    default:
      return combine<4, true>(n, z, c, x);
  }
}

// z = sum_i c_i X_i (X_0 may be z)
int linear_combination(int count, double* c, N_Vector* x, N_Vector z) {
  if (count < 1) return -1;
  const sunindextype n = length(z);
  const double* group[4];
  for (int first = 0; first < count; first += 4) {
    const int k = std::min(4, count - first);
    for (int i = 0; i < k; ++i) group[i] = data(x[first + i]);
    combine_group(k, first > 0, n, data(z), c + first, group);
  }
  return 0;
}
// Z_i = a_i x + Y_i (Z_i may be Y_i)
int scale_add_multi(int count, double* a, N_Vector x, N_Vector* y, N_Vector* z) {
  if (count < 1) return -1;
  const double* xx = data(x);
  for (int i = 0; i < count; ++i) {
    const double ai = a[i];
    const double* yy = data(y[i]);
    double* zz = data(z[i]);
    for_each_entry(length(x), [=](sunindextype j) { zz[j] = ai * xx[j] + yy[j]; });
  }
  return 0;
}
// d_i = x . Y_i
int dot_multi(int count, N_Vector x, N_Vector* y, double* d) {
  if (count < 1) return -1;
  for (int i = 0; i < count; ++i) d[i] = dot(x, y[i]);
  return 0;
}

}  // namespace

N_Vector make_heat_vector(sunindextype n, SUNContext context) {
  if (n < 1) throw std::invalid_argument("make_heat_vector: length " + std::to_string(n) + " < 1");
  N_Vector v = N_VNewEmpty(context);
  if (!v) throw std::runtime_error("N_VNewEmpty returned NULL");
  N_Vector_Ops ops = v->ops;
  ops->nvgetvectorid = get_id;
  ops->nvclone = clone;
  ops->nvcloneempty = clone_empty;
  ops->nvdestroy = destroy;
  ops->nvspace = space;
  ops->nvgetarraypointer = get_array;
  ops->nvsetarraypointer = set_array;
  ops->nvgetlength = get_length;
  ops->nvlinearsum = linear_sum;
  ops->nvconst = set_constant;
  ops->nvprod = product;
  ops->nvdiv = quotient;
  ops->nvscale = scale;
  ops->nvabs = absolute;
  ops->nvinv = inverse;
  ops->nvaddconst = add_constant;
  ops->nvdotprod = dot;
  ops->nvmaxnorm = max_norm;
  ops->nvwrmsnorm = wrms_norm;
  ops->nvwrmsnormmask = wrms_norm_mask;
  ops->nvmin = minimum;
  ops->nvwl2norm = weighted_l2_norm;
  ops->nvl1norm = l1_norm;
  ops->nvcompare = compare;
  ops->nvinvtest = inverse_test;
  ops->nvconstrmask = constraint_mask;
  ops->nvminquotient = min_quotient;
  ops->nvlinearcombination = linear_combination;
  ops->nvscaleaddmulti = scale_add_multi;
  ops->nvdotprodmulti = dot_multi;
  auto* c = new (std::nothrow) Content;
  double* values = c ? allocate(n) : nullptr;
  if (!values) {
    delete c;
    N_VFreeEmpty(v);
    throw std::runtime_error("make_heat_vector: out of memory for " + std::to_string(n) + " values");
  }
  c->length = n;
  c->data = c->owned = values;
  v->content = c;
  return v;
}

bool is_heat_vector(N_Vector v) { return v && v->ops && v->ops->nvgetvectorid == get_id; }

}  // namespace thermosph
