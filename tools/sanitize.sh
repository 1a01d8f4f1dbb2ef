#!/usr/bin/env bash
# The sanitizer checks (.ci/run, after the release build): the whole test suite built with
# AddressSanitizer and UndefinedBehaviorSanitizer (BCCRAY_SANITIZE) in build-asan, then every
# fuzz target for FUZZ_SECONDS (default 20) each (tools/fuzz.sh). The SPIR-V comes from the
# release build in build/ (BCCRAY_SPIRV_FROM) when there is one, which is brought up to date first.
set -euo pipefail
cd "$(dirname "$0")/.."
spirv=()
if [ -f build/CMakeCache.txt ]; then
  cmake --build build -j2 --target bccray_host
  spirv=(-DBCCRAY_SPIRV_FROM="$PWD/build/generated")
  # The same SPIR-V: lavapipe's compiled shaders from the release suite's run are reused.
  spirv+=(-DBCCRAY_TEST_MESA_CACHE="$PWD/build/test-output/mesa-cache")
fi
# -O1, as AddressSanitizer's documentation advises: it compiles in about 0.6 of -O2's time
# (engine/cpu_raycaster.cpp: 7.3 s against 11.7 s; the whole build 292-306 s against 393 s), and
# the suite takes 395-409 s against 322-379 s (keeping the engine at -O2 made no difference: the
# time is the sanitizers'). Line tables only (-g1): the reports keep file and line, and the build
# is faster than with -g.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DBCCRAY_WERROR=ON -DBCCRAY_SANITIZE=ON "${spirv[@]}"
cmake --build build-asan -j2
BCCRAY_REQUIRE_VULKAN=1 ctest --test-dir build-asan --output-on-failure -j2
tools/fuzz.sh "${FUZZ_SECONDS:-20}"
