# Lints one compile-time variant of a shader: inserts `#define <NAME> 1` for each name of
# DEFINE (a comma-separated list; NAME=VALUE defines NAME as VALUE) after the #version line
# (as the renderer does) and runs glslangValidator on the result.
# cmake -DVALIDATOR=... -DSOURCE=face.frag -DDEFINE=VAGUS_MATERIAL,VAGUS_SKIN
#   [-DLIBRARY=hair_light.glsl] -DOUT=dir -P lint_variant.cmake
file(READ ${SOURCE} text)
string(FIND "${text}" "\n" eol)
math(EXPR after "${eol} + 1")
string(SUBSTRING "${text}" 0 ${after} head)
string(SUBSTRING "${text}" ${after} -1 tail)
get_filename_component(name ${SOURCE} NAME_WE)
get_filename_component(ext ${SOURCE} EXT)
string(REPLACE "," "_" tag "${DEFINE}")
string(REPLACE "=" "" tag "${tag}")
set(variant ${OUT}/${name}_${tag}${ext})
string(REPLACE "," ";" names "${DEFINE}")
set(defines "")
foreach(define ${names})
  if(define MATCHES "^([A-Z_]+)=(.+)$")  # NAME=VALUE: #define NAME VALUE
    string(APPEND defines "#define ${CMAKE_MATCH_1} ${CMAKE_MATCH_2}\n")
  else()
    string(APPEND defines "#define ${define} 1\n")
  endif()
endforeach()
set(library "")
if(LIBRARY)  # functions the renderer inserts after the defines (hair_light.glsl)
  file(READ ${LIBRARY} library)
endif()
file(WRITE ${variant} "${head}${defines}${library}${tail}")
execute_process(COMMAND ${VALIDATOR} ${variant} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE out)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${variant}:\n${out}")
endif()
