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
fi
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DBCCRAY_WERROR=ON -DBCCRAY_SANITIZE=ON "${spirv[@]}"
cmake --build build-asan -j2
BCCRAY_REQUIRE_VULKAN=1 ctest --test-dir build-asan --output-on-failure -j2
tools/fuzz.sh "${FUZZ_SECONDS:-20}"
