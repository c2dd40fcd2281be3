#pragma once
// CVODE's state and work vectors: a SUNDIALS N_Vector implementation of our own.
//
// Why not N_VNew_Serial / N_VNew_OpenMP: Debian's libsundials_nvecserial and
// libsundials_nvecopenmp 6.4.1 are built without optimisation (objdump: every loop
// keeps its index and running sum on the stack, one element per ~10 cycles), and on
// a 100k-unknown AMG-PCG heat run they were 38% of the CPU samples (perf, session 7).
// This module is the same operations, compiled with the project's flags, threaded on
// OpenMP's static schedule from kThreadedVectorLength unknowns, with the fused operations
// CVODE uses for its Nordsieck array (linear combination, scale-add-multi,
// dot-product-multi).
//
// Every operation follows the SUNDIALS 6 N_Vector definitions (User Guide, "Description
// of the NVECTOR modules"), e.g. WrmsNorm(x, w) = sqrt(sum_i (x_i w_i)^2 / n),
// ConstrMask, InvTest and MinQuotient as in the serial module. Sums are taken over
// fixed blocks of 2048 entries and the block sums added in block order, so a result is
// the same on any number of threads.
#include <sundials/sundials_context.h>
#include <sundials/sundials_nvector.h>

namespace thermosph {

// Length from which the operations run on OpenMP threads. Measured on the 2-core VM
// (z = a x + b y, 2 threads): at 1e5 entries threaded 24 us against 30 us serial with
// a spinning runtime, 55 us against 34 us with OMP_WAIT_POLICY=passive (thermosph's
// default: waking the second thread costs more than the loop); at 1e6 threaded 200-240 us
// against 510-550 us serial. Streaming loops this short gain from threads only above
// a few 1e5 entries.
constexpr sunindextype kThreadedVectorLength = 200'000;

/// A new vector of length n (contents uninitialised), owned by the caller:
/// free with N_VDestroy. Throws std::runtime_error when out of memory.
N_Vector make_heat_vector(sunindextype n, SUNContext context);

/// True for vectors made by make_heat_vector (and their clones).
bool is_heat_vector(N_Vector v);

}  // namespace thermosph
