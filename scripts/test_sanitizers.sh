#!/bin/sh
# Second CI build: AddressSanitizer + UndefinedBehaviorSanitizer over the unit and
# verification tests (the regression checks run the Release build in test.sh).
set -e
cd "$(dirname "$0")/.."
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DTHERMOSPH_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake --build build-asan --parallel --target unit_tests verification_tests scene_fuzz
# Leak checking stays on; OpenMP's thread pool is joined at exit, so it reports no leaks.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
ctest --test-dir build-asan --output-on-failure --parallel 2 -L "unit|verification"
