cmake_minimum_required(VERSION 3.25)
project(bccray VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BCCRAY_WERROR "Treat compiler warnings as errors" OFF)
# Off when bccray is a subproject (add_subdirectory) of an application.
option(BCCRAY_BUILD_TOOLS "Build the bccray command (needs CLI11, Teem, nifticlib)" ${PROJECT_IS_TOP_LEVEL})
option(BCCRAY_BUILD_TESTS "Build the test suite" ${PROJECT_IS_TOP_LEVEL})
option(BCCRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (tools/sanitize.sh)" OFF)
option(BCCRAY_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; tools/fuzz.sh)" OFF)
# Unity builds (CMake's UNITY_BUILD, batches of 8 files): the files of a target include the same
# heavy headers (CLI11, nlohmann-json, Vulkan, doctest) and instantiate the same templates, which
# cost more than their own code; a batch parses and instantiates them once. The sanitizer build
# compiles in 197 s instead of 319 s (2 cores), the command's files in the release build in 24 s
# instead of 95 s. An edit then recompiles its file's batch (OFF: file by file, for a development
# tree). The images cannot change: the CPU code rounds the same whatever is inlined
# (-ffp-contract=off, no fast math, SSE arithmetic), which the tests check bit for bit.
option(BCCRAY_UNITY_BUILD "Compile each target's files in unity batches" ON)
if(BCCRAY_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()
# The shaders compile to the same SPIR-V in every configuration, and the sanitizer and fuzzing
# builds are extra builds beside a normal one: they can take its headers instead of compiling
# them again (minutes). The directory must be up to date with shaders/ (a finished build's).
set(BCCRAY_SPIRV_FROM "" CACHE PATH "Copy the *.spv.h headers from this generated/ directory of another build instead of compiling the shaders (they name that build's .spv files, which must stay)")
if(BCCRAY_SPIRV_FROM AND NOT EXISTS ${BCCRAY_SPIRV_FROM}/target_rgba8.spv.h)
  message(FATAL_ERROR "BCCRAY_SPIRV_FROM=${BCCRAY_SPIRV_FROM} holds no SPIR-V headers (build that build first)")
endif()

find_package(Vulkan REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
if(NOT BCCRAY_SPIRV_FROM)
  find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
  find_program(SPIRV_OPT spirv-opt REQUIRED)
endif()

# Bit-comparable CPU reference: no FMA contraction, no fast-math (docs/reference.md#floating-point).
add_compile_options(-ffp-contract=off -fno-fast-math -Wall -Wextra -Wshadow -Wconversion -Wno-sign-conversion
  # `VkFooInfo info{VK_STRUCTURE_TYPE_FOO}` value-initialises the rest: the Vulkan idiom.
  -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12's SLP vectoriser folds a double -> float -> double round trip of paired values into a
  # no-op (tests/test_lattice.cpp "toolchain" case); the reference depends on IEEE conversions.
  add_compile_options(-fno-tree-slp-vectorize)
endif()
if(BCCRAY_WERROR)
  add_compile_options(-Werror)
endif()
if(BCCRAY_FUZZ AND NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "BCCRAY_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++): libFuzzer is part of clang")
endif()
if(BCCRAY_SANITIZE OR BCCRAY_FUZZ)
  # Every project target; the system libraries (Teem, nifticlib, zlib, the Vulkan loader, Mesa)
  # stay uninstrumented. A UB report is an error that stops the process, so a test cannot pass
  # over one.
  set(BCCRAY_SANITIZER_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_compile_options(${BCCRAY_SANITIZER_FLAGS})
  add_link_options(${BCCRAY_SANITIZER_FLAGS})
endif()
if(BCCRAY_FUZZ)
  # Coverage feedback from all project code; the fuzz targets link libFuzzer's main (tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

# --- shaders: compiled at build time, embedded as uint32 arrays (build tree only) ---
set(BCCRAY_SHADER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/shaders)
file(GLOB BCCRAY_SHARED_HEADERS CONFIGURE_DEPENDS ${BCCRAY_SHADER_DIR}/shared/*.h)
set(BCCRAY_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${BCCRAY_GEN_DIR} ${BCCRAY_GEN_DIR}/spv)
# The schemes and the render shader's feature sets, from their one declaration in
# shaders/shared/interface.h (BCC_SCHEME_LIST, BCC_FEATURE_SET_LIST).
set(BCCRAY_INTERFACE_H ${BCCRAY_SHADER_DIR}/shared/interface.h)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${BCCRAY_INTERFACE_H})
file(READ ${BCCRAY_INTERFACE_H} BCCRAY_INTERFACE_TEXT)
string(REPLACE "\\" "" BCCRAY_INTERFACE_TEXT "${BCCRAY_INTERFACE_TEXT}") # line continuations
string(REGEX MATCHALL "X_SCHEME\\([^)]*\\)|X_FEATURES\\([^)]*\\)|#define BCC_(MODE|TARGET_FORMAT)_[A-Z0-9]+ +[0-9]+"
  BCCRAY_INTERFACE_LINES "${BCCRAY_INTERFACE_TEXT}")
# BCCRAY_SCHEMES: module names (the IDs in lower case) in the list's order; BCCRAY_SCHEME_INDEX_<name>: its
# BCC_SCHEME index. BCCRAY_FEATURE_SETS: "mode shading preclass" by index. BCCRAY_TARGET_FORMATS: the
# target pass's image formats (lower case) by BCC_TARGET_FORMAT_* value.
set(BCCRAY_SCHEMES)
set(BCCRAY_FEATURE_SETS)
set(BCCRAY_TARGET_FORMATS)
foreach(line IN LISTS BCCRAY_INTERFACE_LINES)
  if(line MATCHES "^#define BCC_MODE_([A-Z]+) +([0-9]+)")
    set(BCCRAY_MODE_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  elseif(line MATCHES "^#define BCC_TARGET_FORMAT_([A-Z0-9]+) +([0-9]+)")
    list(LENGTH BCCRAY_TARGET_FORMATS n)
    if(NOT n EQUAL CMAKE_MATCH_2)
      message(FATAL_ERROR "${BCCRAY_INTERFACE_H}: target format '${line}' out of order")
    endif()
    string(TOLOWER ${CMAKE_MATCH_1} name)
    list(APPEND BCCRAY_TARGET_FORMATS ${name})
  elseif(line MATCHES "^X_SCHEME\\( *([0-9]+), *([A-Z0-9_]+),.*, *([01]) *\\)$")
    string(TOLOWER ${CMAKE_MATCH_2} name)
    list(APPEND BCCRAY_SCHEMES ${name})
    set(BCCRAY_SCHEME_INDEX_${name} ${CMAKE_MATCH_1})
    set(BCCRAY_SCHEME_BOX_${name} ${CMAKE_MATCH_3})
  elseif(line MATCHES "^X_FEATURES\\( *([0-9]+), *BCC_MODE_([A-Z]+), *([01]), *([01]) *\\)")
    list(LENGTH BCCRAY_FEATURE_SETS fs)
    if(NOT DEFINED BCCRAY_MODE_${CMAKE_MATCH_2} OR NOT fs EQUAL CMAKE_MATCH_1)
      message(FATAL_ERROR "${BCCRAY_INTERFACE_H}: feature set '${line}' out of order or of an unknown mode")
    endif()
    list(APPEND BCCRAY_FEATURE_SETS "${BCCRAY_MODE_${CMAKE_MATCH_2}} ${CMAKE_MATCH_3} ${CMAKE_MATCH_4}")
  else()
    message(FATAL_ERROR "${BCCRAY_INTERFACE_H}: cannot read '${line}'")
  endif()
endforeach()
list(LENGTH BCCRAY_SCHEMES BCCRAY_SCHEME_COUNT)
list(LENGTH BCCRAY_FEATURE_SETS BCCRAY_FEATURE_SET_COUNT)
if(BCCRAY_SCHEME_COUNT EQUAL 0 OR BCCRAY_FEATURE_SET_COUNT EQUAL 0)
  message(FATAL_ERROR "${BCCRAY_INTERFACE_H}: no schemes or no feature sets read")
endif()
set(BCCRAY_SPIRV_HEADERS)
set(BCCRAY_SPIRV_INCLUDES "")
set(BCCRAY_SPIRV_RAYCAST_CASES "")
set(BCCRAY_SPIRV_PROBE_CASES "")
set(BCCRAY_SPIRV_FILTERED_CASES "")
set(BCCRAY_SPIRV_PROBE_FILTERED_CASES "")
# The schemes of BCC_SCHEME_FILTERED (shaders/shared/interface.h), by module name.
set(BCCRAY_FILTERED_SCHEMES cc_trilinear bcc_sheared)
# Each module: glslang without optimisation (a fraction of a second), then spirv-opt with
# BCCRAY_SPIRV_OPT_PASSES, then spirv_embed writes the header (a declaration, and the assembler's
# .incbin of the module: array initialisers of all 123 took GCC 6 s to parse). Optimised SPIR-V
# matters: lavapipe builds a pipeline several times faster from it, and the code runs faster. The
# passes are those of `glslangValidator -Os` (= `spirv-opt -Os`, SPIRV-Tools 2023.1), preceded by
# six that work on each function before anything is inlined: they remove the branches that are
# already constant (the scheme, the feature set: shaders/shared/schemes.h, BCC_PIPELINE_SCHEME)
# and the functions that nothing calls then, and bring the locals into SSA form. -Os alone
# inlines first, so every call site carried every scheme's code (a 117 KB module grew to 5.5 MB,
# 8.8 MB for the box splines),
# and it took 10-25 s a module; these take 0.6-19 s (docs/building.md). In some of the box-spline
# modules the reconstruction and gradient stay functions (BCCRAY_SPIRV_DONT_INLINE, marked
# DontInline between glslang and spirv-opt; lavapipe inlines them when it builds the pipeline):
# spirv-opt then takes 1.2-1.5 s instead of 12-14 s. Two passes are added to -Os's: the cheap
# single-block and single-store eliminations before its first SSA rewrite after inlining (the
# slowest pass), which then has fewer variables left: the same modules byte for byte, in 0.88 of
# the optimiser's time. --compact-ids last: lavapipe's SPIR-V translation allocates per id (the
# optimiser leaves id bounds of 100-230 thousand for some 7 thousand ids), and pipelines build in
# 0.75-0.96 of the time from compact modules (docs/building.md).
set(BCCRAY_SPIRV_OPT_PASSES
  --eliminate-dead-branches --eliminate-dead-functions --eliminate-local-single-block
  --eliminate-local-single-store --ssa-rewrite --eliminate-dead-code-aggressive
  # spirv-opt -Os:
  --wrap-opkill --eliminate-dead-branches --merge-return --inline-entry-points-exhaustive
  --eliminate-dead-functions --private-to-local --scalar-replacement=0
  --eliminate-local-single-block --eliminate-local-single-store --ssa-rewrite --ccp --loop-unroll
  --eliminate-dead-branches --simplify-instructions --scalar-replacement=0 --eliminate-local-single-store
  --if-conversion --simplify-instructions --eliminate-dead-code-aggressive --eliminate-dead-branches
  --merge-blocks --convert-local-access-chains --eliminate-local-single-block --eliminate-dead-code-aggressive
  --copy-propagate-arrays --vector-dce --eliminate-dead-inserts --eliminate-dead-members
  --eliminate-local-single-store --merge-blocks --ssa-rewrite --redundancy-elimination --simplify-instructions
  --eliminate-dead-code-aggressive --cfg-cleanup --compact-ids)
if(NOT BCCRAY_SPIRV_FROM)
  # The host tool that embeds a module (built for the build machine, before the shaders).
  add_executable(bccray_spirv_embed tools/gen/spirv_embed.cpp)
endif()
set(BCCRAY_SPIRV_DONT_INLINE reconBCCBoxSpline gradBCCBoxSpline)
# In every render and probe module, the read of one sample stays a function: inlined, each of its
# call sites (16 in an unshaded sheared module, 48 in a shaded one) carried the branches over eight
# bricks and four voxel types, which only the pipeline's specialisation constants decide. Modules
# are 25-45% smaller, spirv-opt takes 30% less time, the validation layer checks a pipeline in
# 20-40% less time, and lavapipe builds one in 2.4% less (median; render time unchanged,
# docs/building.md). fetchVoxel, the raycast's wrapper with pre-classification and lattice
# gradients, made lavapipe 5% slower to build pipelines.
set(BCCRAY_SPIRV_DONT_INLINE_ALL fetchSample)
# One module: `defines` for glslang; ARGN: functions to keep from spirv-opt's inliner.
function(bccray_spirv shader variant defines)
  set(out ${BCCRAY_GEN_DIR}/${shader}_${variant}.spv.h)
  if(BCCRAY_SPIRV_FROM)
    set(from ${BCCRAY_SPIRV_FROM}/${shader}_${variant}.spv.h)
    add_custom_command(
      OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -E copy ${from} ${out}
      DEPENDS ${from}
      COMMENT "SPIR-V: ${shader}_${variant}.spv.h from ${BCCRAY_SPIRV_FROM}"
      VERBATIM)
  else()
    set(spv ${BCCRAY_GEN_DIR}/spv/${shader}_${variant})
    # glslang's depfile names the includes this module really has: a change to one shared header
    # rebuilds the modules that include it, and nothing else. Its target is glslang's output,
    # which must be this command's OUTPUT (a depfile naming another file is ignored: the modules
    # with DontInline marks once missed every header change so).
    set(mark)
    set(optIn ${spv}.unopt.spv)
    if(ARGN)
      set(optIn ${spv}.marked.spv)
      set(mark COMMAND bccray_spirv_embed --dont-inline ${spv}.unopt.spv ${optIn} ${ARGN})
    endif()
    add_custom_command(
      OUTPUT ${spv}.unopt.spv
      COMMAND ${GLSLANG_VALIDATOR} -V --quiet --target-env vulkan1.2 ${defines} -I${BCCRAY_SHADER_DIR}
              --depfile ${spv}.d -o ${spv}.unopt.spv ${BCCRAY_SHADER_DIR}/${shader}.comp
      DEPENDS ${BCCRAY_SHADER_DIR}/${shader}.comp
      DEPFILE ${spv}.d
      COMMENT "glslang: ${shader}.comp (${variant})"
      VERBATIM)
    add_custom_command(
      OUTPUT ${out}
      ${mark}
      COMMAND ${SPIRV_OPT} ${BCCRAY_SPIRV_OPT_PASSES} ${optIn} -o ${spv}.spv
      COMMAND bccray_spirv_embed ${spv}.spv bccray_spirv_${shader}_${variant} ${out}
      DEPENDS ${spv}.unopt.spv bccray_spirv_embed
      COMMENT "spirv-opt: ${shader}_${variant}"
      VERBATIM)
  endif()
  set(BCCRAY_SPIRV_HEADERS ${BCCRAY_SPIRV_HEADERS} ${out} PARENT_SCOPE)
  set(BCCRAY_SPIRV_INCLUDES "${BCCRAY_SPIRV_INCLUDES}#include \"${shader}_${variant}.spv.h\"\n" PARENT_SCOPE)
endfunction()
# For work on the shaders: compile only these schemes (a list of BCCRAY_SCHEMES names), so that a
# change to a shared header rebuilds a few modules instead of 80; the others report that no SPIR-V
# is embedded. Empty (the default): every scheme.
set(BCCRAY_SPIRV_ONLY "" CACHE STRING "Compile only these schemes' shaders (development builds)")
foreach(scheme IN LISTS BCCRAY_SCHEMES)
  if(BCCRAY_SPIRV_ONLY AND NOT scheme IN_LIST BCCRAY_SPIRV_ONLY)
    continue()
  endif()
  set(index ${BCCRAY_SCHEME_INDEX_${scheme}})
  set(keep)
  if(BCCRAY_SCHEME_BOX_${scheme})
    set(keep ${BCCRAY_SPIRV_DONT_INLINE})
  endif()
  bccray_spirv(probe ${scheme} "-DBCC_SCHEME=${index}" ${BCCRAY_SPIRV_DONT_INLINE_ALL} ${keep})
  string(APPEND BCCRAY_SPIRV_PROBE_CASES "    case ${index}: return {bccray_spirv_probe_${scheme}, bccray_spirv_probe_${scheme}_words};\n")
  set(fs 0)
  foreach(features IN LISTS BCCRAY_FEATURE_SETS)
    separate_arguments(f UNIX_COMMAND "${features}")
    list(GET f 0 mode)
    list(GET f 1 shading)
    list(GET f 2 preclass)
    # Only unshaded dvr with post-classification and mip keep the box splines functions: lavapipe
    # built those pipelines 10-14% faster so, but shaded ones 14-17% slower (the gradient shares
    # its frame and fetches with the value once both are inlined), pre-classified 5% and iso 40%
    # slower (tools/compare_builds.py; docs/building.md).
    set(keepHere)
    if(NOT shading AND NOT preclass AND NOT mode EQUAL BCCRAY_MODE_ISO)
      set(keepHere ${keep})
    endif()
    list(APPEND keepHere ${BCCRAY_SPIRV_DONT_INLINE_ALL})
    bccray_spirv(raycast ${scheme}_f${fs}
      "-DBCC_SCHEME=${index};-DBCC_MODE=${mode};-DBCC_SHADING=${shading};-DBCC_PRECLASS=${preclass}" ${keepHere})
    string(APPEND BCCRAY_SPIRV_RAYCAST_CASES
      "    case ${index} * BCC_FEATURE_SET_COUNT + ${fs}:\n        return {bccray_spirv_raycast_${scheme}_f${fs}, bccray_spirv_raycast_${scheme}_f${fs}_words};\n")
    # Hardware filtering (shaders/filtered.glsl): the schemes of BCC_SCHEME_FILTERED, feature sets
    # without pre-classification (its channels are reconstructed from the samples).
    if(scheme IN_LIST BCCRAY_FILTERED_SCHEMES AND NOT preclass)
      bccray_spirv(raycast ${scheme}_filtered_f${fs}
        "-DBCC_SCHEME=${index};-DBCC_MODE=${mode};-DBCC_SHADING=${shading};-DBCC_PRECLASS=0;-DBCC_FETCH_FILTERED=1" ${keepHere})
      string(APPEND BCCRAY_SPIRV_FILTERED_CASES
        "    case ${index} * BCC_FEATURE_SET_COUNT + ${fs}:\n        return {bccray_spirv_raycast_${scheme}_filtered_f${fs}, bccray_spirv_raycast_${scheme}_filtered_f${fs}_words};\n")
    endif()
    math(EXPR fs "${fs} + 1")
  endforeach()
  if(scheme IN_LIST BCCRAY_FILTERED_SCHEMES)
    bccray_spirv(probe ${scheme}_filtered "-DBCC_SCHEME=${index};-DBCC_FETCH_FILTERED=1")
    string(APPEND BCCRAY_SPIRV_PROBE_FILTERED_CASES "    case ${index}: return {bccray_spirv_probe_${scheme}_filtered, bccray_spirv_probe_${scheme}_filtered_words};\n")
  endif()
endforeach()
foreach(scheme IN LISTS BCCRAY_SPIRV_ONLY)
  if(NOT scheme IN_LIST BCCRAY_SCHEMES)
    message(FATAL_ERROR "BCCRAY_SPIRV_ONLY: no scheme '${scheme}' (schemes: ${BCCRAY_SCHEMES})")
  endif()
endforeach()
# The target pass (<bccray/renderer.hpp>: RenderTarget), one module per storage-image format.
set(index 0)
foreach(format IN LISTS BCCRAY_TARGET_FORMATS)
  bccray_spirv(target ${format} "-DBCC_TARGET_FORMAT=${index}")
  math(EXPR index "${index} + 1")
endforeach()
configure_file(host/spirv.cpp.in ${BCCRAY_GEN_DIR}/spirv.cpp @ONLY)

# --- engine: device-independent core (no Vulkan, no file formats) ---
add_library(bccray_engine STATIC
  engine/lattice.cpp
  engine/volume.cpp
  engine/transfer_function.cpp
  engine/render_setup.cpp
  engine/cpu_raycaster.cpp
  engine/image.cpp
  engine/accuracy.cpp
  engine/resample.cpp
  engine/prefilter.cpp
  engine/box_spline.cpp
  engine/macrocells.cpp
  engine/gradients.cpp
  engine/distributed.cpp)
# Include roots. An application (installed package or add_subdirectory) sees include/ alone:
# <bccray/...>, the public API. The shared GLSL/C++ headers that a public header needs
# (<bccray/shared/params.h>) are copied into the build tree's include/ (and installed beside the
# public headers). Inside the project, "volume.hpp" and friends resolve in include/bccray/ too,
# and engine/, shaders/ and host/ are private (bccray_internal, for the command and the tests).
set(BCCRAY_BUILD_INCLUDE_DIR ${CMAKE_CURRENT_BINARY_DIR}/include)
foreach(header IN LISTS BCCRAY_SHARED_HEADERS)
  get_filename_component(name ${header} NAME)
  configure_file(${header} ${BCCRAY_BUILD_INCLUDE_DIR}/bccray/shared/${name} COPYONLY)
endforeach()
set(BCCRAY_PRIVATE_INCLUDE_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/include/bccray ${CMAKE_CURRENT_SOURCE_DIR}/engine
  ${BCCRAY_SHADER_DIR})
target_include_directories(bccray_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${BCCRAY_BUILD_INCLUDE_DIR}>
  PRIVATE ${BCCRAY_PRIVATE_INCLUDE_DIRS})
target_link_libraries(bccray_engine PUBLIC glm::glm PRIVATE nlohmann_json::nlohmann_json)
# The public headers are C++20 (std::span, designated initialisers in the examples): consumers too.
target_compile_features(bccray_engine PUBLIC cxx_std_20)
find_package(Threads REQUIRED)
target_link_libraries(bccray_engine PUBLIC Threads::Threads)

# --- the library an application embeds: <bccray/bccray.hpp>, bccray::bccray ---
# host/: one responsibility per file (host/renderer_impl.hpp lists them).
add_library(bccray_renderer STATIC
  host/vk_util.cpp
  host/registry.cpp
  host/memory.cpp
  host/pipeline_cache.cpp
  host/pipelines.cpp
  host/submit_wait.cpp
  host/upload.cpp
  host/frame.cpp
  host/target_pass.cpp
  host/probe.cpp
  host/renderer.cpp
  ${BCCRAY_GEN_DIR}/spirv.cpp
  ${BCCRAY_SPIRV_HEADERS})
target_include_directories(bccray_renderer PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/host ${BCCRAY_PRIVATE_INCLUDE_DIRS}
  ${BCCRAY_GEN_DIR})
target_link_libraries(bccray_renderer PUBLIC bccray_engine Vulkan::Vulkan)
set_target_properties(bccray_renderer PROPERTIES OUTPUT_NAME bccray EXPORT_NAME bccray)
add_library(bccray::bccray ALIAS bccray_renderer)

# Below: the bccray command and what only it and the tests need (a project that embeds bccray
# through add_subdirectory builds the library alone, without CLI11, Teem or nifticlib).
if(BCCRAY_BUILD_TESTS AND NOT BCCRAY_BUILD_TOOLS)
  message(FATAL_ERROR "BCCRAY_BUILD_TESTS needs BCCRAY_BUILD_TOOLS (the tests run the bccray command)")
endif()
if(BCCRAY_BUILD_TOOLS)
find_package(CLI11 CONFIG REQUIRED)

# The project's own code (the command, its Vulkan layer, the tests) reaches the internal headers.
add_library(bccray_internal INTERFACE)
target_include_directories(bccray_internal INTERFACE ${BCCRAY_PRIVATE_INCLUDE_DIRS} ${CMAKE_CURRENT_SOURCE_DIR}/host)

# --- volume files: the readers and writers of the command and the tests (not in the library) ---
# Teem's NRRD, nifticlib (its NIfTI-2 library, which reads NIfTI-1 too), zlib, libbz2. Found
# directly: Debian 12's TeemConfig.cmake and NIFTIConfig.cmake both name library paths that do not
# exist (Teem's build directory; /usr/lib instead of the multiarch directory). nifticlib is PUBLIC
# so that the tests can write NIfTI files with nifticlib itself (nifti2_io.h includes <znzlib.h>
# from the nifti directory).
find_package(ZLIB REQUIRED)
find_package(BZip2 REQUIRED)
find_path(TEEM_INCLUDE_DIR teem/nrrd.h REQUIRED)
find_library(TEEM_LIBRARY teem REQUIRED)
find_path(NIFTI_INCLUDE_DIR nifti2_io.h PATH_SUFFIXES nifti REQUIRED)
find_library(NIFTI2_LIBRARY nifti2 REQUIRED)
find_library(ZNZ_LIBRARY znz REQUIRED)
add_library(bccray_io STATIC
  engine/io/common.cpp
  engine/io/compression.cpp
  engine/io/nifti.cpp
  engine/io/nrrd_header.cpp
  engine/io/nrrd_read.cpp
  engine/io/nrrd_write.cpp
  engine/io/raw.cpp
  engine/io/samples.cpp
  engine/io/teem.cpp
  engine/io/volume_io.cpp)
target_include_directories(bccray_io SYSTEM PRIVATE ${TEEM_INCLUDE_DIR} PUBLIC ${NIFTI_INCLUDE_DIR})
target_link_libraries(bccray_io PUBLIC bccray_engine bccray_internal ${NIFTI2_LIBRARY} ${ZNZ_LIBRARY}
  PRIVATE ${TEEM_LIBRARY} ZLIB::ZLIB BZip2::BZip2 nlohmann_json::nlohmann_json)

# --- bccray's own instance, device and submit-and-wait layer (the command and the tests; not the
# library: tools/vulkan/) ---
add_library(bccray_host STATIC
  tools/vulkan/context.cpp
  tools/vulkan/submit.cpp
  tools/vulkan/vulkan_backend.cpp)
target_include_directories(bccray_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tools/vulkan)
target_link_libraries(bccray_host PUBLIC bccray_renderer bccray_io bccray_internal)

# --- the bccray command ---
# Code that does little arithmetic of its own - the command's options, scenes and reports, and
# the tests that drive the command, the renderer or the readers (tests/CMakeLists.txt) - is
# compiled at -O1 in optimised builds and at -O0 under the sanitizers: the rendering is the
# libraries', at the build's own level. Its CLI11- and JSON-heavy files compile in two thirds of
# the time (tools/scene.cpp: 13.1 s at -O3, 8.8 s at -O1; under ASan 23 s at -O1, 15 s at -O0),
# and under the sanitizers nothing is optimised away from their view.
function(bccray_light_code target)
  if(BCCRAY_SANITIZE)
    target_compile_options(${target} PRIVATE -O0)
  elseif(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
    target_compile_options(${target} PRIVATE -O1)
  endif()
endfunction()

# --- MPI: distributed rendering (<bccray/mpi.hpp>; bccray render --distributed) ---
# On at top level (the command's --distributed); a subproject opts in.
option(BCCRAY_MPI "Build distributed rendering over MPI (OpenMPI: libopenmpi-dev)" ${PROJECT_IS_TOP_LEVEL})
if(BCCRAY_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  add_library(bccray_mpi STATIC engine/mpi.cpp)
  target_link_libraries(bccray_mpi PUBLIC bccray_engine MPI::MPI_CXX)
  target_include_directories(bccray_mpi PRIVATE ${BCCRAY_PRIVATE_INCLUDE_DIRS})
  set_target_properties(bccray_mpi PROPERTIES EXPORT_NAME mpi)
  add_library(bccray::mpi ALIAS bccray_mpi)
  # The C API only: no deprecated C++ bindings (their headers warn under -Werror).
  target_compile_definitions(bccray_mpi PUBLIC OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
endif()

add_executable(bccray tools/bccray.cpp tools/render_command.cpp tools/probe_command.cpp tools/accuracy_command.cpp
  tools/bench_command.cpp tools/bench_report.cpp tools/bench_skipping.cpp tools/resample_command.cpp tools/scene.cpp
  tools/points.cpp
  tools/common_options.cpp
  tools/backend_options.cpp
  tools/args.cpp
  tools/view/view_command.cpp
  tools/view/view_model.cpp
  tools/view/presenter.cpp
  tools/view/panel.cpp
  tools/view/script.cpp)
target_include_directories(bccray PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tools ${CMAKE_CURRENT_SOURCE_DIR}/tools/view)
# `bccray view`: GLFW's window and surface, Dear ImGui's panel. Debian's libimgui.a holds ImGui and
# its GLFW and Vulkan backends (headers in /usr/include/imgui, backends/ below it).
find_package(glfw3 CONFIG REQUIRED)
find_path(IMGUI_INCLUDE_DIR imgui.h PATH_SUFFIXES imgui REQUIRED)
find_library(IMGUI_LIBRARY imgui REQUIRED)
find_library(STB_LIBRARY stb REQUIRED) # libimgui.a's font rasteriser and rectangle packer (libstb-dev)
target_include_directories(bccray SYSTEM PRIVATE ${IMGUI_INCLUDE_DIR})
target_link_libraries(bccray PRIVATE bccray_host CLI11::CLI11 nlohmann_json::nlohmann_json glfw ${IMGUI_LIBRARY} ${STB_LIBRARY})
# `bccray --version`: the project's version, written only in project() above.
target_compile_definitions(bccray PRIVATE BCCRAY_VERSION="${PROJECT_VERSION}")
if(BCCRAY_MPI)
  target_sources(bccray PRIVATE tools/distributed_render.cpp)
  target_link_libraries(bccray PRIVATE bccray_mpi)
  target_compile_definitions(bccray PRIVATE BCCRAY_HAVE_MPI=1)
endif()
bccray_light_code(bccray)
if(NOT BCCRAY_UNITY_BUILD)
  # File by file, the command's heavy headers are parsed once, into a precompiled header
  # (tools/scene.cpp: 10.2 s -> 8.3 s). In unity batches it does not pay (24 s against 37 s).
  target_precompile_headers(bccray PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <vulkan/vulkan.h> <glm/glm.hpp>
    <algorithm> <chrono> <cmath> <cstdio> <filesystem> <fstream> <map> <memory> <optional> <sstream> <string>
    <vector>)
endif()
if(BCCRAY_SANITIZE)
  # Executables that open Vulkan keep its libraries loaded for LeakSanitizer's stacks.
  add_library(bccray_keep_libraries_loaded OBJECT tests/keep_libraries_loaded.cpp)
  target_link_options(bccray_keep_libraries_loaded INTERFACE -Wl,--export-dynamic-symbol=dlclose)
  target_link_libraries(bccray PRIVATE bccray_keep_libraries_loaded)
endif()
# Writes shaders/shared/box_spline_tables.h (run by hand; tools/box_spline_tables.cpp says how; the
# test box_spline_tables_current checks that the committed file is its output).
add_executable(box_spline_tables tools/box_spline_tables.cpp)
target_link_libraries(box_spline_tables PRIVATE bccray_engine bccray_internal)
endif() # BCCRAY_BUILD_TOOLS

if(BCCRAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(BCCRAY_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# --- installation: the CMake package bccray (find_package(bccray CONFIG); docs/embedding.md) ---
# libbccray.a (bccray::bccray) and libbccray_engine.a (bccray::engine), the public headers of
# include/bccray/ (<bccray/bccray.hpp>; the shared headers they need in include/bccray/shared/),
# and the bccray command. The volume file readers (bccray_io) and the
# command's Vulkan layer (bccray_host) are not part of the package. Off by default in a subproject,
# whose application installs what it needs.
option(BCCRAY_INSTALL "Generate the install rules and the CMake package" ${PROJECT_IS_TOP_LEVEL})
set_target_properties(bccray_engine PROPERTIES EXPORT_NAME engine)
add_library(bccray::engine ALIAS bccray_engine)
include(GNUInstallDirs)
target_include_directories(bccray_engine PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_include_directories(bccray_renderer PUBLIC $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
if(BCCRAY_INSTALL)
  include(CMakePackageConfigHelpers)
  set(BCCRAY_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/bccray)
  install(TARGETS bccray_engine bccray_renderer EXPORT bccrayTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  if(BCCRAY_MPI)
    install(TARGETS bccray_mpi EXPORT bccrayTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  endif()
  if(BCCRAY_BUILD_TOOLS)
    install(TARGETS bccray RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
  file(GLOB BCCRAY_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/bccray/*.hpp)
  install(FILES ${BCCRAY_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bccray)
  install(FILES ${BCCRAY_SHARED_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/bccray/shared)
  install(EXPORT bccrayTargets NAMESPACE bccray:: DESTINATION ${BCCRAY_CMAKE_DIR})
  configure_package_config_file(cmake/bccrayConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/bccrayConfig.cmake
    INSTALL_DESTINATION ${BCCRAY_CMAKE_DIR})
  # 0.x: a minor version may change the API.
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bccrayConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bccrayConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/bccrayConfigVersion.cmake
    DESTINATION ${BCCRAY_CMAKE_DIR})
endif()
