# Tests: doctest executables, one ctest entry per test case.
find_package(doctest CONFIG REQUIRED)
include(${doctest_DIR}/doctest.cmake)

# Every Vulkan test runs on lavapipe, resolved here once, so results do not depend on which GPUs a
# machine has. (Without the manifest the loader's default search applies.)
file(GLOB BCCRAY_LVP_ICD /usr/share/vulkan/icd.d/lvp_icd*.json /usr/local/share/vulkan/icd.d/lvp_icd*.json)
set(BCCRAY_TEST_ENV "MESA_SHADER_CACHE_DIR=${CMAKE_BINARY_DIR}/test-output/mesa-cache")
if(BCCRAY_LVP_ICD)
  list(GET BCCRAY_LVP_ICD 0 BCCRAY_LVP_ICD_FIRST)
  list(APPEND BCCRAY_TEST_ENV "VK_DRIVER_FILES=${BCCRAY_LVP_ICD_FIRST}" "VK_ICD_FILENAMES=${BCCRAY_LVP_ICD_FIRST}")
endif()
if(BCCRAY_SANITIZE)
  # The Vulkan loader, lavapipe (Mesa, LLVM) and the validation layer are not instrumented but
  # allocate through ASan's malloc; lsan.supp silences the leaks they leave (never project code).
  # The full unwinder on malloc gives whole leak stacks through those frame-pointer-less
  # libraries, which the suppressions match on.
  set(BCCRAY_SANITIZER_ENV
    "ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0:strict_string_checks=1:detect_stack_use_after_return=1"
    "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp:print_suppressions=0"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  list(APPEND BCCRAY_TEST_ENV ${BCCRAY_SANITIZER_ENV})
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
  if(BCCRAY_SANITIZE)
    doctest_discover_tests(${name} TEST_PREFIX "${name}/" ADD_LABELS 0
      PROPERTIES ENVIRONMENT "${BCCRAY_SANITIZER_ENV}" LABELS "${label}")
  else()
    doctest_discover_tests(${name} TEST_PREFIX "${name}/" ADD_LABELS 0 PROPERTIES LABELS "${label}")
  endif()
endfunction()

bccray_test(test_lattice unit test_lattice.cpp)
bccray_test(test_kernels unit test_kernels.cpp)
bccray_test(test_conformance vulkan test_conformance.cpp)
bccray_test(test_features vulkan test_features.cpp)
bccray_test(test_cli cli test_cli.cpp)
add_dependencies(test_cli bccray)
bccray_test(test_schemes unit test_schemes.cpp test_schemes_bcc.cpp)
bccray_engine_test(test_resample unit test_resample.cpp)
bccray_engine_test(test_io unit test_io.cpp)
target_link_libraries(test_io PRIVATE BZip2::BZip2) # writes bzip2 NRRD data
