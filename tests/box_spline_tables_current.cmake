# The committed shaders/shared/box_spline_tables.h is what tools/box_spline_tables.cpp writes now.
# Run as: cmake -DGENERATOR=<exe> -DCOMMITTED=<file> -DOUT=<scratch file> -P box_spline_tables_current.cmake
execute_process(COMMAND ${GENERATOR} OUTPUT_FILE ${OUT} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "box_spline_tables failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -E compare_files ${OUT} ${COMMITTED} RESULT_VARIABLE diff)
if(NOT diff EQUAL 0)
  message(FATAL_ERROR "${COMMITTED} is stale: regenerate it (tools/box_spline_tables.cpp says how)")
endif()
