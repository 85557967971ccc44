# vagus_cli: the command-line conventions every Vagus program shares (CLI11, header only).
add_library(vagus_cli INTERFACE)
target_include_directories(vagus_cli INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_cli INTERFACE CLI11::CLI11)
