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

# face.frag is compiled in nine variants (renderer/src/gl/face_pass.cpp: four built-in, five
# for the imported materials), for the hair (hair_pass.cpp) and the deferred skin
# (renderer/src/gl/deferred_skin.cpp), each also with the still tier's VAGUS_STILL; lint each.
if(GLSLANG_VALIDATOR)
  foreach(define VAGUS_SKIN VAGUS_EYE VAGUS_MOUTH VAGUS_DEBUG VAGUS_HAIR VAGUS_DEFERRED)
    add_test(NAME shader_lint.face.frag.${define}
             COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                     -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/face.frag -DDEFINE=${define}
                     -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
    set_tests_properties(shader_lint.face.frag.${define} PROPERTIES LABELS shaders)
  endforeach()
  # The variants that call hair_light.glsl's functions, with it inserted as the renderer does
  # (hair_pass.cpp, face_pass.cpp).
  set(library ${CMAKE_CURRENT_SOURCE_DIR}/hair_light.glsl)
  add_test(NAME shader_lint.hair.vert
           COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                   -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/hair.vert -DDEFINE=VAGUS_HAIR
                   -DLIBRARY=${library} -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
  set_tests_properties(shader_lint.hair.vert PROPERTIES LABELS shaders)
  # The imported materials' variants (FacePass::material_variant), and the still tier's.
  foreach(defines VAGUS_MATERIAL VAGUS_MATERIAL,VAGUS_OPAQUE VAGUS_MATERIAL,VAGUS_MATERIAL_HAIR
                  VAGUS_MATERIAL,VAGUS_SKIN VAGUS_MATERIAL,VAGUS_SKIN,VAGUS_OPAQUE
                  VAGUS_STILL,VAGUS_MATERIAL,VAGUS_SKIN,VAGUS_OPAQUE)
    string(REPLACE "," "." tag "${defines}")
    add_test(NAME shader_lint.face.frag.${tag}
             COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                     -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/face.frag -DDEFINE=${defines}
                     -DLIBRARY=${library} -DOUT=${CMAKE_CURRENT_BINARY_DIR}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
    set_tests_properties(shader_lint.face.frag.${tag} PROPERTIES LABELS shaders)
  endforeach()
  # The still tier (VAGUS_STILL) and its scattering: the deferred skin's shading pass that
  # writes diffuse and specular apart, and the composite (deferred_skin.cpp, subsurface.cpp).
  foreach(defines VAGUS_STILL,VAGUS_SKIN VAGUS_STILL,VAGUS_EYE VAGUS_STILL,VAGUS_MOUTH
                  VAGUS_STILL,VAGUS_SKIN,VAGUS_DEFERRED,VAGUS_SSS
                  VAGUS_STILL,VAGUS_SKIN,VAGUS_DEFERRED,VAGUS_SSS_COMPOSITE)
    string(REPLACE "," "." tag "${defines}")
    add_test(NAME shader_lint.face.frag.${tag}
             COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                     -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/face.frag -DDEFINE=${defines}
                     -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
    set_tests_properties(shader_lint.face.frag.${tag} PROPERTIES LABELS shaders)
  endforeach()
  # The shadow map's alpha test (shadow_pass.cpp).
  foreach(name shadow.vert shadow.frag)
    add_test(NAME shader_lint.${name}.VAGUS_ALPHA_TEST
             COMMAND ${CMAKE_COMMAND} -DVALIDATOR=${GLSLANG_VALIDATOR}
                     -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/${name} -DDEFINE=VAGUS_ALPHA_TEST
                     -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/lint_variant.cmake)
    set_tests_properties(shader_lint.${name}.VAGUS_ALPHA_TEST PROPERTIES LABELS shaders)
  endforeach()
endif()
