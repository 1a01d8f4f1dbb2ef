# steps.cmake - the embed tests' install and build steps (tests/CMakeLists.txt, label embed).
#   cmake -DSTEP=install -DBUILD_DIR=B -DPREFIX=P -P steps.cmake
#       a fresh `cmake --install B --prefix P`
#   cmake -DSTEP=build -DSOURCE_DIR=S -DBINARY_DIR=B [-DFRESH=ON] "-DOPTIONS=-Da=1|-Db=2" [-DSPIRV_ONLY=a,b]
#         -P steps.cmake
#       configures S in B with OPTIONS ('|'-separated; SPIRV_ONLY becomes -DBCCRAY_SPIRV_ONLY=a;b) and
#       builds its target embed_example (in a subdirectory build, only the library and the example)
cmake_minimum_required(VERSION 3.25)

function(run)
  string(JOIN " " shown ${ARGN})
  message(STATUS "${shown}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${shown}")
  endif()
endfunction()

if(STEP STREQUAL "install")
  file(REMOVE_RECURSE ${PREFIX})
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${PREFIX})
  foreach(f include/bccray/bccray.hpp include/bccray/renderer.hpp include/bccray/shared/params.h)
    if(NOT EXISTS ${PREFIX}/${f})
      message(FATAL_ERROR "the install left out ${f}")
    endif()
  endforeach()
  # lib/ or lib/<multiarch>/, as GNUInstallDirs chose.
  file(GLOB_RECURSE installed RELATIVE ${PREFIX} ${PREFIX}/*)
  foreach(f libbccray.a libbccray_engine.a cmake/bccray/bccrayConfig.cmake cmake/bccray/bccrayConfigVersion.cmake
      cmake/bccray/bccrayTargets.cmake)
    string(REPLACE "." "\\." pattern "^lib[^/]*(/[^/]+)?/${f}$")
    set(found ${installed})
    list(FILTER found INCLUDE REGEX "${pattern}")
    if(NOT found)
      message(FATAL_ERROR "the install left out ${f}")
    endif()
  endforeach()
  if(EXISTS ${PREFIX}/include/bccray/volume_io.hpp)
    message(FATAL_ERROR "volume_io.hpp is not part of the package")
  endif()
elseif(STEP STREQUAL "build")
  if(FRESH)
    file(REMOVE_RECURSE ${BINARY_DIR})
  endif()
  string(REPLACE "|" ";" options "${OPTIONS}")
  if(SPIRV_ONLY)
    # One argument holding a list: passed quoted, not through run().
    string(REPLACE "," ";" only "${SPIRV_ONLY}")
    message(STATUS "cmake -S ${SOURCE_DIR} -B ${BINARY_DIR} ${OPTIONS} -DBCCRAY_SPIRV_ONLY=${SPIRV_ONLY}")
    execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BINARY_DIR} ${options} "-DBCCRAY_SPIRV_ONLY=${only}"
      RESULT_VARIABLE rc)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "configuring ${BINARY_DIR} failed (${rc})")
    endif()
  else()
    run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${BINARY_DIR} ${options})
  endif()
  run(${CMAKE_COMMAND} --build ${BINARY_DIR} --target embed_example -j 2)
else()
  message(FATAL_ERROR "STEP must be install or build")
endif()
