# libFuzzer targets (VAGUS_FUZZ=ON, clang only; scripts/fuzz.sh configures build-fuzz and runs
# them). The convention, so that a target is added by adding files and nothing else:
#
#   tests/fuzz/NAME_fuzz.cpp      one executable NAME_fuzz, defining LLVMFuzzerTestOneInput;
#                                 a line "// fuzz-link: LIB [LIB...]" names the CMake targets
#                                 it links (e.g. "// fuzz-link: vagus_server"), nothing else;
#                                 where one source file is enough, "// fuzz-sources: PATH..."
#                                 and "// fuzz-include: DIR..." (from the repository root)
#                                 compile it into the target instead of linking its library
#   tests/fuzz/corpus/NAME_fuzz/  its seed corpus: a few tiny files (scripts/fuzz.sh copies
#                                 it into build-fuzz, so new inputs never land in the tree)
#   tests/fuzz/NAME_fuzz.dict     optional libFuzzer dictionary, passed when present
#
# Every library of this tree is compiled with -fsanitize=fuzzer-no-link,address,undefined
# (root CMakeLists.txt); the targets add libFuzzer's main. `ninja vagus_fuzz` builds them all
# and only what they link: no tests, no benchmarks.
add_custom_target(vagus_fuzz)
file(GLOB VAGUS_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cpp)
foreach(src ${VAGUS_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  file(STRINGS ${src} link_lines REGEX "^// fuzz-link:")
  set(libs)
  foreach(line ${link_lines})
    string(REGEX REPLACE "^// fuzz-link:[ \t]*" "" line "${line}")
    separate_arguments(named UNIX_COMMAND "${line}")
    list(APPEND libs ${named})
  endforeach()
  foreach(kind sources include)
    set(${kind})
    file(STRINGS ${src} lines REGEX "^// fuzz-${kind}:")
    foreach(line ${lines})
      string(REGEX REPLACE "^// fuzz-${kind}:[ \t]*" "" line "${line}")
      separate_arguments(named UNIX_COMMAND "${line}")
      foreach(path ${named})
        list(APPEND ${kind} ${CMAKE_SOURCE_DIR}/${path})
      endforeach()
    endforeach()
  endforeach()
  add_executable(${name} ${src} ${sources})
  target_link_libraries(${name} PRIVATE ${libs})
  target_include_directories(${name} PRIVATE ${include})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  vagus_target_defaults(${name})
  add_dependencies(vagus_fuzz ${name})
endforeach()
