#!/bin/sh
# Build and run the whole test suite (unit, verification, regression) with ctest.
set -e
cd "$(dirname "$0")/.."
./scripts/build.sh
ctest --test-dir build --output-on-failure --parallel 2
