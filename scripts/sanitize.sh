#!/usr/bin/env bash
# Builds demcal with AddressSanitizer and UndefinedBehaviorSanitizer in build-sanitize/ and runs the
# whole test suite there; any report fails the run (halt_on_error). Takes about 4x the normal build
# and test time. Usage: scripts/sanitize.sh [ctest arguments, e.g. -R scene]
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build-sanitize -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DDEMCAL_SANITIZE=address,undefined -DDEMCAL_PCH=OFF > /dev/null
cmake --build build-sanitize -j "${JOBS:-2}"
# Leaks are not checked: OpenMPI and OpenMP keep allocations to process exit by design.
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:halt_on_error=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
cd build-sanitize
ctest -j "${JOBS:-2}" --output-on-failure "$@"
