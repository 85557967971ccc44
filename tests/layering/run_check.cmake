# Configures SOURCE_DIR into SCRATCH_DIR with --graphviz, then runs check_layers.py on it.
file(REMOVE_RECURSE ${SCRATCH_DIR})
file(MAKE_DIRECTORY ${SCRATCH_DIR})
# Every library, with its links whatever their kind (PUBLIC, PRIVATE, INTERFACE).
file(WRITE ${SCRATCH_DIR}/CMakeGraphVizOptions.cmake
     "set(GRAPHVIZ_GENERATE_PER_TARGET FALSE)\nset(GRAPHVIZ_GENERATE_DEPENDERS FALSE)\n")
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${SCRATCH_DIR} -G Ninja
          -DVAGUS_BUILD_BENCH=ON -DVAGUS_BUILD_GL_TESTS=${GL_TESTS}
          --graphviz=${SCRATCH_DIR}/targets.dot
  WORKING_DIRECTORY ${SCRATCH_DIR}
  RESULT_VARIABLE configured OUTPUT_QUIET ERROR_VARIABLE errors)
if(NOT configured EQUAL 0)
  message(FATAL_ERROR "layering: the scratch configure failed:\n${errors}")
endif()
execute_process(COMMAND python3 ${SOURCE_DIR}/tests/layering/check_layers.py ${SOURCE_DIR}
                        ${SCRATCH_DIR}/targets.dot
                RESULT_VARIABLE checked)
if(NOT checked EQUAL 0)
  message(FATAL_ERROR "layering: rules broken (above)")
endif()
