# bml_schema: the XSDs of BML 1.0 as Vagus accepts it (bml-1.0.xsd, which includes
# bml-types.xsd and imports bml-coreextensions-1.0.xsd and vagus-1.0.xsd) and an example
# document for every element. ctest validates every example with xmllint, and checks that
# every example in examples/invalid/ is refused with a schema validity error (not merely
# a malformed file or a schema that fails to compile).
find_program(VAGUS_XMLLINT xmllint)
if(NOT VAGUS_XMLLINT)
  message(WARNING "xmllint not found (Debian: libxml2-utils): schema tests are not added")
  return()
endif()

set(VAGUS_BML_SCHEMA ${CMAKE_CURRENT_SOURCE_DIR}/bml-1.0.xsd)

# The schemas themselves are well-formed XML Schema documents.
foreach(xsd bml-types.xsd bml-1.0.xsd bml-coreextensions-1.0.xsd vagus-1.0.xsd)
  add_test(NAME schema.wellformed.${xsd}
           COMMAND ${VAGUS_XMLLINT} --noout ${CMAKE_CURRENT_SOURCE_DIR}/${xsd})
  set_tests_properties(schema.wellformed.${xsd} PROPERTIES LABELS schema)
endforeach()

file(GLOB VAGUS_BML_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/examples/*.xml)
foreach(example ${VAGUS_BML_EXAMPLES})
  get_filename_component(name ${example} NAME_WE)
  add_test(NAME schema.valid.${name}
           COMMAND ${VAGUS_XMLLINT} --noout --schema ${VAGUS_BML_SCHEMA} ${example})
  set_tests_properties(schema.valid.${name} PROPERTIES LABELS schema)
endforeach()

file(GLOB VAGUS_BML_INVALID CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/examples/invalid/*.xml)
foreach(example ${VAGUS_BML_INVALID})
  get_filename_component(name ${example} NAME_WE)
  add_test(NAME schema.invalid.${name}
           COMMAND ${VAGUS_XMLLINT} --noout --schema ${VAGUS_BML_SCHEMA} ${example})
  set_tests_properties(schema.invalid.${name} PROPERTIES LABELS schema
                       PASS_REGULAR_EXPRESSION "Schemas validity error"
                       FAIL_REGULAR_EXPRESSION "failed to compile;parser error")
endforeach()
