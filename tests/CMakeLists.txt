# Tests: doctest executables, one ctest entry per test case.
find_package(doctest CONFIG REQUIRED)
include(${doctest_DIR}/doctest.cmake)

# Every Vulkan test runs on lavapipe, resolved here once, so results do not depend on which GPUs a
# machine has. (Without the manifest the loader's default search applies.)
file(GLOB BCCRAY_LVP_ICD /usr/share/vulkan/icd.d/lvp_icd*.json /usr/local/share/vulkan/icd.d/lvp_icd*.json)
set(BCCRAY_TEST_ENV "MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/test-output/mesa-cache"
  "XDG_CACHE_HOME=${CMAKE_BINARY_DIR}/test-output/cache")
if(BCCRAY_LVP_ICD)
  list(GET BCCRAY_LVP_ICD 0 BCCRAY_LVP_ICD_FIRST)
  list(APPEND BCCRAY_TEST_ENV "VK_DRIVER_FILES=${BCCRAY_LVP_ICD_FIRST}" "VK_ICD_FILENAMES=${BCCRAY_LVP_ICD_FIRST}")
endif()
set(BCCRAY_TEST_OUTPUT_DIR ${CMAKE_BINARY_DIR}/test-output)
file(MAKE_DIRECTORY ${BCCRAY_TEST_OUTPUT_DIR})

add_library(bccray_test_support STATIC test_main.cpp support.cpp)
target_link_libraries(bccray_test_support PUBLIC bccray_host doctest::doctest)
target_compile_definitions(bccray_test_support PUBLIC
  BCCRAY_TEST_OUTPUT_DIR="${BCCRAY_TEST_OUTPUT_DIR}"
  BCCRAY_EXE="$<TARGET_FILE:bccray>")

function(bccray_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bccray_test_support nlohmann_json::nlohmann_json)
  doctest_discover_tests(${name} TEST_PREFIX "${name}/" ADD_LABELS 0
    PROPERTIES ENVIRONMENT "${BCCRAY_TEST_ENV}" LABELS "${label}")
endfunction()

# Engine-only tests: no Vulkan, no shaders (they build without the SPIR-V).
add_library(bccray_engine_test_main STATIC test_main.cpp)
target_link_libraries(bccray_engine_test_main PUBLIC bccray_engine doctest::doctest)
target_compile_definitions(bccray_engine_test_main PUBLIC BCCRAY_TEST_OUTPUT_DIR="${BCCRAY_TEST_OUTPUT_DIR}")
function(bccray_engine_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bccray_engine_test_main)
  doctest_discover_tests(${name} TEST_PREFIX "${name}/" ADD_LABELS 0 PROPERTIES LABELS "${label}")
endfunction()

bccray_test(test_lattice unit test_lattice.cpp)
bccray_test(test_kernels unit test_kernels.cpp)
bccray_test(test_conformance vulkan test_conformance.cpp)
bccray_test(test_features vulkan test_features.cpp)
bccray_test(test_skipping vulkan test_skipping.cpp)
bccray_test(test_cli cli test_cli.cpp)
add_dependencies(test_cli bccray)
bccray_test(test_schemes unit test_schemes.cpp test_schemes_bcc.cpp)
bccray_engine_test(test_resample unit test_resample.cpp)
bccray_engine_test(test_io unit test_io.cpp)
# Adversarial numerics (issue 7): points on and one ulp beside every cell boundary, extreme rays
# and settings; BCCRAY_STRESS_LONG=1 (or --long) runs 10^6+ cases.
bccray_test(test_stress stress test_stress_probe.cpp test_stress_rays.cpp)
