# vagus-character: a character's parts, targets and AU rig (info), and glTF export (export).
add_executable(vagus_character main.cpp)
set_target_properties(vagus_character PROPERTIES OUTPUT_NAME vagus-character)
target_link_libraries(vagus_character PRIVATE vagus_renderer vagus_cli)
vagus_target_defaults(vagus_character)
