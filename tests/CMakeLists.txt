# The gtest suites' environment. ctest --parallel 2 runs two test processes on the
# cores at once: their OpenMP threads sleep while they wait (what thermosph chooses
# itself on a busy machine, sph/runtime_defaults.hpp). With libgomp's spinning default the verification tests
# took 503 s against 40 s (2026-12-15, 2 cores). No result depends on the policy.
set(THERMOSPH_TEST_ENVIRONMENT OMP_WAIT_POLICY=passive)
add_subdirectory(unit)
add_subdirectory(verification)
add_subdirectory(regression)
add_subdirectory(fuzz)
