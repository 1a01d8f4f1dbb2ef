# libFuzzer targets (BCCRAY_FUZZ, clang): one per file reader and text parser. tools/fuzz.sh
# builds them and runs each on its seed corpus, corpus/<target>.
add_custom_target(fuzz)
function(bccray_fuzz name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tools)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzz ${name})
endfunction()

foreach(reader raw nrrd nifti volume)
  bccray_fuzz(fuzz_${reader})
  target_link_libraries(fuzz_${reader} PRIVATE bccray_io)
endforeach()
bccray_fuzz(fuzz_tf)
target_link_libraries(fuzz_tf PRIVATE bccray_io)
bccray_fuzz(fuzz_points ${PROJECT_SOURCE_DIR}/tools/points.cpp)
target_link_libraries(fuzz_points PRIVATE bccray_io)
# The scene code shares the command's option structs, whose header names the Vulkan backend's types;
# the code that opens the backend is in tools/backend_options.cpp, not linked here, so that this
# target builds without the renderer (its headers only).
bccray_fuzz(fuzz_scene ${PROJECT_SOURCE_DIR}/tools/scene.cpp ${PROJECT_SOURCE_DIR}/tools/common_options.cpp
  ${PROJECT_SOURCE_DIR}/tools/args.cpp)
target_include_directories(fuzz_scene PRIVATE ${PROJECT_SOURCE_DIR}/tools/vulkan)
target_link_libraries(fuzz_scene PRIVATE bccray_io Vulkan::Headers CLI11::CLI11 nlohmann_json::nlohmann_json)
