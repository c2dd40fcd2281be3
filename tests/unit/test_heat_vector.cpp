// CVODE's vectors (thermal/solver/heat_vector.hpp): every operation against SUNDIALS'
// own serial module on the same data, below and above the threading threshold; the
// fused operations against their definitions, with the aliasing CVODE uses (z = X_0,
// Z_i = Y_i); reductions identical on one and two threads; clone and array-pointer
// semantics.
#include <gtest/gtest.h>
#include <nvector/nvector_serial.h>
#include <omp.h>

#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include "thermal/solver/heat_vector.hpp"

using namespace thermosph;

namespace {

struct ContextHolder {
  SUNContext context = nullptr;
  ContextHolder() { EXPECT_EQ(SUNContext_Create(nullptr, &context), 0); }
  ~ContextHolder() { SUNContext_Free(&context); }
};
struct VectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
using Vector = std::unique_ptr<std::remove_pointer_t<N_Vector>, VectorDeleter>;

double* values(const Vector& v) { return N_VGetArrayPointer(v.get()); }

// A pair (ours, SUNDIALS serial) holding the same values.
struct Pair {
  Vector ours, serial;
  Pair(sunindextype n, SUNContext c, const std::vector<double>& init)
      : ours(make_heat_vector(n, c)), serial(N_VNew_Serial(n, c)) {
    std::copy(init.begin(), init.end(), values(ours));
    std::copy(init.begin(), init.end(), values(serial));
  }
};

std::vector<double> random_values(sunindextype n, unsigned seed, double lo, double hi) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(lo, hi);
  std::vector<double> v(n);
  for (auto& x : v) x = d(gen);
  return v;
}

void expect_same(const Vector& ours, const Vector& serial, sunindextype n, const char* what) {
  const double* a = values(ours);
  const double* b = values(serial);
  for (sunindextype j = 0; j < n; ++j) ASSERT_NEAR(a[j], b[j], 1e-15 * (1.0 + std::fabs(b[j]))) << what << " at " << j;
}

class HeatVectorOps : public ::testing::TestWithParam<sunindextype> {};

TEST_P(HeatVectorOps, EveryOperationMatchesSundialsSerial) {
  const sunindextype n = GetParam();
  ContextHolder ctx;
  SUNContext c = ctx.context;
  Pair x(n, c, random_values(n, 1, -2.0, 2.0)), y(n, c, random_values(n, 2, -3.0, 3.0));
  Pair w(n, c, random_values(n, 3, 0.1, 5.0)), z(n, c, std::vector<double>(n, 0.0));
  std::vector<double> mask = random_values(n, 4, -1.0, 1.0), constraint(n), denom = random_values(n, 5, -1.0, 1.0);
  for (sunindextype j = 0; j < n; ++j) {
    constraint[j] = static_cast<double>(static_cast<int>(j % 5) - 2);
    if (j % 7 == 0) denom[j] = 0.0;
  }
  Pair id(n, c, mask), cons(n, c, constraint), den(n, c, denom);
  auto both = [&](auto op, const char* what) {
    op(x.ours.get(), y.ours.get(), z.ours.get());
    op(x.serial.get(), y.serial.get(), z.serial.get());
    expect_same(z.ours, z.serial, n, what);
  };
  both([](N_Vector a, N_Vector b, N_Vector r) { N_VLinearSum(0.7, a, -1.3, b, r); }, "LinearSum");
  both([](N_Vector a, N_Vector b, N_Vector r) { N_VLinearSum(1.0, a, 1.0, b, r); }, "LinearSum(1, 1)");
  both([](N_Vector, N_Vector, N_Vector r) { N_VConst(3.25, r); }, "Const");
  both([](N_Vector a, N_Vector b, N_Vector r) { N_VProd(a, b, r); }, "Prod");
  both([](N_Vector a, N_Vector b, N_Vector r) { N_VDiv(a, b, r); }, "Div");
  both([](N_Vector a, N_Vector, N_Vector r) { N_VScale(-2.5, a, r); }, "Scale");
  both([](N_Vector a, N_Vector, N_Vector r) { N_VAbs(a, r); }, "Abs");
  both([](N_Vector a, N_Vector, N_Vector r) { N_VInv(a, r); }, "Inv");
  both([](N_Vector a, N_Vector, N_Vector r) { N_VAddConst(a, 0.125, r); }, "AddConst");
  both([](N_Vector a, N_Vector, N_Vector r) { N_VCompare(1.0, a, r); }, "Compare");
  // In place, as CVODE calls them: z = a z + b y.
  N_VLinearSum(0.5, z.ours.get(), 2.0, y.ours.get(), z.ours.get());
  N_VLinearSum(0.5, z.serial.get(), 2.0, y.serial.get(), z.serial.get());
  expect_same(z.ours, z.serial, n, "LinearSum in place");

  const double reduction_tolerance = 1e-13;
  auto close = [&](double a, double b, const char* what) {
    EXPECT_NEAR(a, b, reduction_tolerance * (1.0 + std::fabs(b))) << what;
  };
  close(N_VDotProd(x.ours.get(), y.ours.get()), N_VDotProd(x.serial.get(), y.serial.get()), "DotProd");
  close(N_VMaxNorm(x.ours.get()), N_VMaxNorm(x.serial.get()), "MaxNorm");
  close(N_VWrmsNorm(x.ours.get(), w.ours.get()), N_VWrmsNorm(x.serial.get(), w.serial.get()), "WrmsNorm");
  close(N_VWrmsNormMask(x.ours.get(), w.ours.get(), id.ours.get()),
        N_VWrmsNormMask(x.serial.get(), w.serial.get(), id.serial.get()), "WrmsNormMask");
  close(N_VMin(x.ours.get()), N_VMin(x.serial.get()), "Min");
  close(N_VWL2Norm(x.ours.get(), w.ours.get()), N_VWL2Norm(x.serial.get(), w.serial.get()), "WL2Norm");
  close(N_VL1Norm(x.ours.get()), N_VL1Norm(x.serial.get()), "L1Norm");
  close(N_VMinQuotient(x.ours.get(), den.ours.get()), N_VMinQuotient(x.serial.get(), den.serial.get()), "MinQuotient");

  // InvTest: false with a zero entry, and 1/x where x != 0.
  EXPECT_EQ(N_VInvTest(den.ours.get(), z.ours.get()), N_VInvTest(den.serial.get(), z.serial.get()));
  EXPECT_FALSE(N_VInvTest(den.ours.get(), z.ours.get()));
  for (sunindextype j = 0; j < n; ++j) {
    if (denom[j] != 0.0) {
      ASSERT_EQ(values(z.ours)[j], 1.0 / denom[j]) << "InvTest at " << j;
    }
  }
  EXPECT_TRUE(N_VInvTest(w.ours.get(), z.ours.get()));

  // ConstrMask: the same mask and verdict; all satisfied for positive x and c >= 0.
  EXPECT_EQ(N_VConstrMask(cons.ours.get(), x.ours.get(), z.ours.get()),
            N_VConstrMask(cons.serial.get(), x.serial.get(), z.serial.get()));
  expect_same(z.ours, z.serial, n, "ConstrMask");
  N_VAbs(cons.ours.get(), cons.ours.get());
  EXPECT_TRUE(N_VConstrMask(cons.ours.get(), w.ours.get(), z.ours.get()));
  EXPECT_EQ(N_VMaxNorm(z.ours.get()), 0.0);
  EXPECT_EQ(N_VGetLength(x.ours.get()), n);
}

INSTANTIATE_TEST_SUITE_P(SerialAndThreaded, HeatVectorOps,
                         ::testing::Values(sunindextype{1}, sunindextype{1000},
                                           sunindextype{kThreadedVectorLength + 4097}));

TEST(HeatVector, FusedOperationsMatchTheirDefinitionsWithAliasing) {
  const sunindextype n = kThreadedVectorLength + 333;
  ContextHolder ctx;
  for (int count = 1; count <= 9; ++count) {
    std::vector<Vector> owned;
    std::vector<N_Vector> xs;
    std::vector<double> coefficient(count);
    std::vector<std::vector<double>> init;
    for (int i = 0; i < count; ++i) {
      init.push_back(random_values(n, 10 + i, -1.0, 1.0));
      owned.emplace_back(make_heat_vector(n, ctx.context));
      std::copy(init[i].begin(), init[i].end(), values(owned[i]));
      xs.push_back(owned[i].get());
      coefficient[i] = 0.3 * i - 1.1;
    }
    // z = sum c_i X_i with z = X_0.
    ASSERT_EQ(N_VLinearCombination(count, coefficient.data(), xs.data(), xs[0]), 0);
    for (sunindextype j = 0; j < n; j += 97) {
      double expected = 0.0;
      for (int i = 0; i < count; ++i) expected += coefficient[i] * init[i][j];
      ASSERT_NEAR(values(owned[0])[j], expected, 1e-14) << count << " vectors, entry " << j;
    }
    // Z_i = a_i x + Y_i in place, x = the last vector (unchanged by the call).
    std::copy(init[0].begin(), init[0].end(), values(owned[0]));
    if (count > 1) {
      ASSERT_EQ(N_VScaleAddMulti(count - 1, coefficient.data(), xs[count - 1], xs.data(), xs.data()), 0);
      for (int i = 0; i + 1 < count; ++i)
        for (sunindextype j = 0; j < n; j += 89)
          ASSERT_NEAR(values(owned[i])[j], coefficient[i] * init[count - 1][j] + init[i][j], 1e-15) << i << ", " << j;
    }
    // d_i = x . Y_i, against the sum taken here in long double from the entries.
    std::vector<double> d(count);
    ASSERT_EQ(N_VDotProdMulti(count, xs[count - 1], xs.data(), d.data()), 0);
    const double* x = values(owned[count - 1]);
    for (int i = 0; i < count; ++i) {
      const double* y = values(owned[i]);
      long double expected = 0.0L, magnitude = 0.0L;
      for (sunindextype j = 0; j < n; ++j) {
        expected += static_cast<long double>(x[j]) * y[j];
        magnitude += std::fabs(static_cast<long double>(x[j]) * y[j]);
      }
      EXPECT_NEAR(d[i], static_cast<double>(expected), 1e-14 * static_cast<double>(magnitude)) << count << ", " << i;
    }
  }
}

TEST(HeatVector, ReductionsAreTheSameOnOneAndTwoThreads) {
  const sunindextype n = 3 * kThreadedVectorLength + 11;
  ContextHolder ctx;
  Vector x(make_heat_vector(n, ctx.context)), w(make_heat_vector(n, ctx.context));
  const auto xv = random_values(n, 21, -1.0, 1.0), wv = random_values(n, 22, 0.0, 1.0);
  std::copy(xv.begin(), xv.end(), values(x));
  std::copy(wv.begin(), wv.end(), values(w));
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const double dot1 = N_VDotProd(x.get(), w.get()), wrms1 = N_VWrmsNorm(x.get(), w.get());
  omp_set_num_threads(2);
  const double dot2 = N_VDotProd(x.get(), w.get()), wrms2 = N_VWrmsNorm(x.get(), w.get());
  omp_set_num_threads(threads);
  EXPECT_EQ(dot1, dot2);
  EXPECT_EQ(wrms1, wrms2);
  // And both equal the sum in long double to rounding.
  long double exact = 0.0L;
  for (sunindextype j = 0; j < n; ++j) exact += static_cast<long double>(xv[j]) * wv[j];
  EXPECT_NEAR(dot1, static_cast<double>(exact), 1e-12);
}

TEST(HeatVector, CloneOwnsItsStorageAndArrayPointerCanBeReplaced) {
  ContextHolder ctx;
  const sunindextype n = 100;
  Vector v(make_heat_vector(n, ctx.context));
  N_VConst(2.0, v.get());
  Vector copy(N_VClone(v.get()));
  ASSERT_TRUE(copy);
  EXPECT_TRUE(is_heat_vector(copy.get()));
  EXPECT_EQ(N_VGetLength(copy.get()), n);
  EXPECT_NE(values(copy), values(v));
  N_VConst(5.0, copy.get());
  EXPECT_EQ(values(v)[n - 1], 2.0);
  sunindextype real_words = 0, integer_words = 0;
  N_VSpace(v.get(), &real_words, &integer_words);
  EXPECT_EQ(real_words, n);
  // A borrowed array: operations write into it; destroying the vector leaves it alone.
  std::vector<double> borrowed(n, 0.0);
  N_VSetArrayPointer(borrowed.data(), copy.get());
  N_VScale(3.0, v.get(), copy.get());
  EXPECT_EQ(borrowed[7], 6.0);
  copy.reset();
  EXPECT_EQ(borrowed[7], 6.0);
  Vector serial(N_VNew_Serial(n, ctx.context));
  EXPECT_FALSE(is_heat_vector(serial.get()));
  EXPECT_FALSE(is_heat_vector(nullptr));
  EXPECT_THROW(make_heat_vector(0, ctx.context), std::invalid_argument);
}

}  // namespace
