# GLSL 4.50 sources, loaded at run time from VAGUS_SHADER_DIR (renderer/CMakeLists.txt points
# it here; the environment variable of the same name overrides it). Linted by
# glslangValidator (OpenGL semantics) from ctest.
find_program(GLSLANG_VALIDATOR glslangValidator)
file(GLOB VAGUS_SHADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.vert
     ${CMAKE_CURRENT_SOURCE_DIR}/*.frag)
if(GLSLANG_VALIDATOR)
  foreach(shader ${VAGUS_SHADERS})
    get_filename_component(name ${shader} NAME)
    if(name STREQUAL "hair.vert")  # needs hair_light.glsl: linted below
      continue()
    endif()
    add_test(NAME shader_lint.${name} COMMAND ${GLSLANG_VALIDATOR} ${shader})
    set_tests_properties(shader_lint.${name} PROPERTIES LABELS shaders)
  endforeach()
else()
  message(WARNING "glslangValidator not found: shader lint tests are not defined")
endif()

# Lints one compile-time variant: shader_lint.<name>.<defines with dots> (lint_variant.cmake).
# DEFINES: comma-separated, NAME=VALUE for a value; LIBRARY: a file inserted after them.
function(vagus_lint_variant name defines library)
  string(REPLACE "," "." tag "${defines}")
  string(REPLACE "=" "" tag "${tag}")
  set(test shader_lint.${name}.${tag})
  add_test(NAME ${test}
           COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                   -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/${name} -DDEFINE=${defines}
                   -DLIBRARY=${library} -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
  set_tests_properties(${test} PROPERTIES LABELS shaders)
endfunction()

# face.frag is compiled in 17 variants (renderer/src/gl/face_pass.cpp: the skin, the debug
# views, one for each of the eye's and the mouth's materials, five for the imported
# materials), for the hair (hair_pass.cpp) and the deferred skin
# (renderer/src/gl/deferred_skin.cpp), each also with the still tier's VAGUS_STILL; lint each.
if(GLSLANG_VALIDATOR)
  foreach(define VAGUS_SKIN VAGUS_EYE VAGUS_MOUTH VAGUS_DEBUG VAGUS_HAIR VAGUS_DEFERRED)
    vagus_lint_variant(face.frag ${define} "")
  endforeach()
  # One material each (VAGUS_PART, MaterialKind's number): the mouth socket, gums and tongue,
  # teeth and the generic (1, 2, 3, 10); sclera, iris, tear film, eye blend, eye occlusion and
  # lashes (4 .. 9).
  foreach(defines VAGUS_MOUTH,VAGUS_PART=1 VAGUS_MOUTH,VAGUS_PART=2 VAGUS_MOUTH,VAGUS_PART=3
                  VAGUS_MOUTH,VAGUS_PART=10 VAGUS_EYE,VAGUS_PART=4 VAGUS_EYE,VAGUS_PART=5
                  VAGUS_EYE,VAGUS_PART=6 VAGUS_EYE,VAGUS_PART=7 VAGUS_EYE,VAGUS_PART=8
                  VAGUS_EYE,VAGUS_PART=9 VAGUS_STILL,VAGUS_EYE,VAGUS_PART=5)
    vagus_lint_variant(face.frag ${defines} "")
  endforeach()
  # The variants that call hair_light.glsl's functions, with it inserted as the renderer does
  # (hair_pass.cpp, face_pass.cpp): the hair's vertex shader, and the imported materials'
  # variants (FacePass::material_variant) with the still tier's.
  set(library ${CMAKE_CURRENT_SOURCE_DIR}/hair_light.glsl)
  add_test(NAME shader_lint.hair.vert
           COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                   -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/hair.vert -DDEFINE=VAGUS_HAIR
                   -DLIBRARY=${library} -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
  set_tests_properties(shader_lint.hair.vert PROPERTIES LABELS shaders)
  foreach(defines VAGUS_MATERIAL VAGUS_MATERIAL,VAGUS_OPAQUE VAGUS_MATERIAL,VAGUS_MATERIAL_HAIR
                  VAGUS_MATERIAL,VAGUS_SKIN VAGUS_MATERIAL,VAGUS_SKIN,VAGUS_OPAQUE
                  VAGUS_STILL,VAGUS_MATERIAL,VAGUS_SKIN,VAGUS_OPAQUE)
    vagus_lint_variant(face.frag ${defines} ${library})
  endforeach()
  # The still tier (VAGUS_STILL) and its scattering: the deferred skin's shading pass that
  # writes diffuse and specular apart, and the composite (deferred_skin.cpp, subsurface.cpp).
  foreach(defines VAGUS_STILL,VAGUS_SKIN VAGUS_STILL,VAGUS_EYE VAGUS_STILL,VAGUS_MOUTH
                  VAGUS_STILL,VAGUS_SKIN,VAGUS_DEFERRED,VAGUS_SSS
                  VAGUS_STILL,VAGUS_SKIN,VAGUS_DEFERRED,VAGUS_SSS_COMPOSITE)
    vagus_lint_variant(face.frag ${defines} "")
  endforeach()
  # The shadow map's alpha test (shadow_pass.cpp).
  foreach(name shadow.vert shadow.frag)
    vagus_lint_variant(${name} VAGUS_ALPHA_TEST "")
  endforeach()
endif()
