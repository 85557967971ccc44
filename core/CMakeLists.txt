# vagus_core: plain data and named limits that the realizer, the renderer, media and the
# server share (FaceState, vagus/limits.h). Header only, depends on nothing; nothing else is
# included across module lines.
add_library(vagus_core INTERFACE)
target_include_directories(vagus_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
