# vagus_realizer: BML parsing, scheduling, physiology and the oculomotor system.
# Knows no GL and no sockets; time comes in through Realizer::step(t).
vagus_glob_sources(REALIZER_SOURCES
  ${CMAKE_CURRENT_SOURCE_DIR}/bml
  ${CMAKE_CURRENT_SOURCE_DIR}/scheduler
  ${CMAKE_CURRENT_SOURCE_DIR}/physiology
  ${CMAKE_CURRENT_SOURCE_DIR}/oculomotor
  ${CMAKE_CURRENT_SOURCE_DIR}/expressions
  ${CMAKE_CURRENT_SOURCE_DIR}/speech
  ${CMAKE_CURRENT_SOURCE_DIR}/core)
add_library(vagus_realizer STATIC ${REALIZER_SOURCES})
target_include_directories(vagus_realizer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# No realizer header needs pugixml or nlohmann-json: they stay private (and nothing here uses glm).
target_link_libraries(vagus_realizer PUBLIC vagus_core
  PRIVATE pugixml::pugixml nlohmann_json::nlohmann_json PkgConfig::ESPEAK)
vagus_target_defaults(vagus_realizer)
