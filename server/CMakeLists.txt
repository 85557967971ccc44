# vagus_server: the daemon's pieces (stream framer, options, sessions, clock thread), linked by
# vagusd, vagus-send, the tests and the benchmarks. vagusd itself is only main.cpp.
vagus_glob_sources(SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_server STATIC ${SERVER_SOURCES})
target_include_directories(vagus_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_server PUBLIC vagus_realizer Boost::headers Threads::Threads)
# Boost.Asio (libboost1.74-dev), header-only; vagus/server/asio.h.
target_compile_definitions(vagus_server PUBLIC BOOST_ASIO_NO_DEPRECATED)
vagus_target_defaults(vagus_server)

# vagus_http: the HTTP side (frames, MJPEG, status, POST /bml, WebSocket); docs/HTTP.md.
add_subdirectory(http)

add_executable(vagusd ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(vagusd PRIVATE vagus_server vagus_http nlohmann_json::nlohmann_json)
# The control panel is served from the source tree unless --web-root or VAGUS_WEB_ROOT says
# otherwise (there is no install layout yet).
target_compile_definitions(vagusd PRIVATE
                           VAGUS_DEFAULT_WEB_ROOT="${CMAKE_SOURCE_DIR}/clients/web")
vagus_target_defaults(vagusd)

# vagus_server_render: the live renderer (RenderSink), kept apart so that vagus-send and the
# library tests need no GL.
file(GLOB_RECURSE SERVER_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_library(vagus_server_render STATIC ${SERVER_RENDER_SOURCES})
target_link_libraries(vagus_server_render PUBLIC vagus_server vagus_renderer vagus_media)
vagus_target_defaults(vagus_server_render)
target_link_libraries(vagusd PRIVATE vagus_server_render)

# bench/server.cpp also measures feedback latency with the live renderer on; bench/ is added
# after this folder, so the link is made once the whole tree has been read.
function(vagus_server_link_render_bench)
  if(TARGET bench_server)
    target_link_libraries(bench_server PRIVATE vagus_server_render)
    target_compile_definitions(bench_server PRIVATE VAGUS_BENCH_RENDER=1)
  endif()
  # bench/stream.cpp runs the real vagusd with rendering and HTTP.
  if(TARGET bench_stream)
    add_dependencies(bench_stream vagusd)
    target_link_libraries(bench_stream PRIVATE vagus_http nlohmann_json::nlohmann_json)
    target_compile_definitions(bench_stream PRIVATE VAGUSD_PATH="$<TARGET_FILE:vagusd>")
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL vagus_server_link_render_bench)
