# The Figure 6 BML files (examples/figure6/, VAGUS_FIGURE6_DIR in vagus_paths.h) are what the
# frame tests play through the Realizer.

# Each Figure 6 file is a valid document of the schema (bml_schema/).
find_program(VAGUS_FIGURE6_XMLLINT xmllint)
if(VAGUS_FIGURE6_XMLLINT)
  file(GLOB VAGUS_FIGURE6_BML CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/examples/figure6/*.bml)
  foreach(file ${VAGUS_FIGURE6_BML})
    get_filename_component(name ${file} NAME_WE)
    add_test(NAME schema.figure6.${name}
             COMMAND ${VAGUS_FIGURE6_XMLLINT} --noout
                     --schema ${CMAKE_SOURCE_DIR}/bml_schema/bml-1.0.xsd ${file})
    set_tests_properties(schema.figure6.${name} PROPERTIES LABELS "schema;figure6")
  endforeach()
  # And so is each file of the other figures (scripts/figure1.sh, figure2.sh, figure4.sh).
  foreach(figure figure1 figure2 figure4)
    file(GLOB files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/examples/${figure}/*.bml)
    foreach(file ${files})
      get_filename_component(name ${file} NAME_WE)
      add_test(NAME schema.${figure}.${name}
               COMMAND ${VAGUS_FIGURE6_XMLLINT} --noout
                       --schema ${CMAKE_SOURCE_DIR}/bml_schema/bml-1.0.xsd ${file})
      set_tests_properties(schema.${figure}.${name} PROPERTIES LABELS "schema;figures")
    endforeach()
  endforeach()
else()
  message(WARNING "xmllint not found (Debian: libxml2-utils): Figure 6 schema tests not added")
endif()

# scripts/figure6.sh end to end at 96x96 per still (vagus-render and ffmpeg needed).
find_program(VAGUS_FIGURE6_FFMPEG ffmpeg)
if(TARGET vagus_render AND VAGUS_FIGURE6_FFMPEG)
  add_test(NAME figure6.script
           COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_SOURCE_DIR} -DBUILD=${CMAKE_BINARY_DIR}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/figure6_script_test -DSIZE=96
                   -P ${CMAKE_CURRENT_LIST_DIR}/figure6_script_check.cmake)
  set_tests_properties(figure6.script PROPERTIES LABELS "gl;figure6" TIMEOUT 300)
endif()

# scripts/figure1.sh, figure2.sh (Figures 2 and 3) and figure4.sh end to end at 96 pixels
# per still (vagus-render, vagus-character, ffmpeg and python3 needed).
find_program(VAGUS_FIGURES_PYTHON python3)
if(TARGET vagus_render AND TARGET vagus_character AND VAGUS_FIGURE6_FFMPEG AND VAGUS_FIGURES_PYTHON)
  add_test(NAME figures.script
           COMMAND ${CMAKE_COMMAND} -DSOURCE=${CMAKE_SOURCE_DIR} -DBUILD=${CMAKE_BINARY_DIR}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/figures_script_test -DSIZE=96
                   -P ${CMAKE_CURRENT_LIST_DIR}/figures_script_check.cmake)
  set_tests_properties(figures.script PROPERTIES LABELS "gl;figures" TIMEOUT 300)
endif()
