# Project-wide warning and sanitizer flags, applied per target with vagus_target_defaults().
function(vagus_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local
                         -Wnon-virtual-dtor -Wno-missing-field-initializers)
  if(VAGUS_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(VAGUS_TSAN)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer
                           -Wno-maybe-uninitialized -O1 -g1)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
  if(VAGUS_SANITIZE)
    # GCC's maybe-uninitialized analysis gives false positives under the sanitizers' extra
    # code (Boost.Beast's basic_parser::put, for one); the optimised tree keeps the warning.
    # -O1 -g1 (line tables: stack traces keep files and lines) compile two to three times faster
    # than the build type's -O2 -g, and -O1 is what ASan's own guide advises. At -O1 under ASan,
    # GCC's clobbered analysis flags std::string internals around libpng's setjmp (image_io.cpp),
    # which the optimised tree's -O2 does not: that warning is also off here.
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                           -fno-sanitize-recover=undefined -Wno-maybe-uninitialized
                           -Wno-clobbered -O1 -g1)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# A library built from every .cpp under the given folders: each module owns its folder,
# so adding a source file never touches a shared list.
function(vagus_glob_sources out)
  set(result)
  foreach(dir ${ARGN})
    file(GLOB_RECURSE found CONFIGURE_DEPENDS "${dir}/*.cpp")
    list(APPEND result ${found})
  endforeach()
  set(${out} ${result} PARENT_SCOPE)
endfunction()
