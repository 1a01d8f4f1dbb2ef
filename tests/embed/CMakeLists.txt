# An application that embeds bccray (embed_example.cpp), built by the test suite (label embed)
# both ways an application gets the library:
#   installed:    cmake -S tests/embed -B B -DCMAKE_PREFIX_PATH=PREFIX     (cmake --install of bccray)
#   subdirectory: cmake -S tests/embed -B B -DBCCRAY_EMBED_SOURCE_DIR=BCCRAY_SOURCE
#                 [-DBCCRAY_SPIRV_FROM=OTHER_BUILD/generated]  (copy the SPIR-V instead of compiling it)
cmake_minimum_required(VERSION 3.25)
project(bccray_embed_example LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

set(BCCRAY_EMBED_SOURCE_DIR "" CACHE PATH "bccray's source tree to add as a subdirectory (empty: find_package(bccray))")
if(BCCRAY_EMBED_SOURCE_DIR)
  add_subdirectory(${BCCRAY_EMBED_SOURCE_DIR} bccray)
else()
  find_package(bccray CONFIG REQUIRED)
endif()
find_path(STB_INCLUDE_DIR stb/stb_image_write.h REQUIRED) # Debian: libstb-dev

add_executable(embed_example embed_example.cpp)
target_include_directories(embed_example SYSTEM PRIVATE ${STB_INCLUDE_DIR})
target_compile_options(embed_example PRIVATE -Wall -Wextra -Wshadow -Wconversion -Wno-missing-field-initializers)
target_link_libraries(embed_example PRIVATE bccray::bccray)
