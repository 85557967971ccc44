cmake_minimum_required(VERSION 3.25)
project(vagus VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(VAGUS_WERROR "Treat warnings as errors" ON)
option(VAGUS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VAGUS_TSAN "Build with ThreadSanitizer (scripts/tsan.sh: the daemon and HTTP tests)" OFF)
option(VAGUS_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(VAGUS_BUILD_GL_TESTS "Build the tests that render through GL (tests/gl*)" ON)
# libFuzzer targets (tests/fuzz, scripts/fuzz.sh): needs clang; every library of the tree is
# then built with -fsanitize=fuzzer-no-link,address,undefined.
option(VAGUS_FUZZ "Build the libFuzzer targets in tests/fuzz (clang only)" OFF)

# Where the daemon and tests look for assets when VAGUS_ASSETS is not set.
get_filename_component(VAGUS_SHARED_ASSETS "${CMAKE_SOURCE_DIR}/../shared/assets" ABSOLUTE)

include(cmake/VagusWarnings.cmake)

find_package(PkgConfig REQUIRED)
find_package(Threads REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Asio and Beast, header-only
find_package(pugixml REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(glm REQUIRED)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)
find_package(glfw3 REQUIRED)
find_package(PNG REQUIRED)
find_package(GTest REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 (grid checksums)
find_package(CLI11 REQUIRED)  # every command line (vagus/cli.h)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(ESPEAK REQUIRED IMPORTED_TARGET espeak-ng)
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)  # OSC for the VMC protocol (vagus_outputs)
if(VAGUS_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

add_compile_definitions(VAGUS_VERSION="${PROJECT_VERSION}"
                        VAGUS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                        VAGUS_DEFAULT_ASSETS="${VAGUS_SHARED_ASSETS}")

if(VAGUS_TSAN)
  # ThreadSanitizer does not model standalone fences (GCC refuses them with -Wtsan): Asio's
  # fenced blocks become no-ops in this tree, whose handlers are ordered by the scheduler's
  # mutex anyway. Every target of the tree gets it, so that Asio's types agree across files.
  add_compile_definitions(BOOST_ASIO_DISABLE_FENCED_BLOCK)
endif()

if(VAGUS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VAGUS_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
  endif()
  # Coverage and sanitizers in every library; tests/fuzz links the fuzzer's main.
  # -Wshadow=local (cmake/VagusWarnings.cmake) is gcc's; clang has no such option.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -Wno-unknown-warning-option -O1 -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()
add_subdirectory(core)
add_subdirectory(image)
add_subdirectory(cli)
add_subdirectory(realizer)
add_subdirectory(renderer)
add_subdirectory(media)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(bml_schema)
add_subdirectory(shaders)
add_subdirectory(tools/vagus_render)
add_subdirectory(tools/vagus_character)
add_subdirectory(tests)
if(VAGUS_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(VAGUS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
