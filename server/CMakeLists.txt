# vagus_asio: the one event-loop library (Boost.Asio from libboost1.74-dev, header only) as
# vagus/asio.h, for the daemon, HTTP and vagus-send alike.
add_library(vagus_asio INTERFACE)
target_include_directories(vagus_asio INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/asio/include)
target_link_libraries(vagus_asio INTERFACE Boost::headers Threads::Threads)
target_compile_definitions(vagus_asio INTERFACE BOOST_ASIO_NO_DEPRECATED)

# vagus_server: the daemon's pieces (stream framer, options, sessions, clock thread), linked by
# vagusd, vagus-send, the tests and the benchmarks. vagusd itself is only main.cpp.
vagus_glob_sources(SERVER_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_server STATIC ${SERVER_SOURCES})
target_include_directories(vagus_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_server PUBLIC vagus_realizer vagus_asio PRIVATE vagus_cli)
vagus_target_defaults(vagus_server)

# vagus_http: the HTTP side (frames, MJPEG, status, POST /bml, WebSocket); docs/HTTP.md.
add_subdirectory(http)

# vagus_outputs: the face channels to other engines' faces (LiveLink Face over UDP, the VMC
# protocol over OSC) on a worker thread of their own; docs/OUTPUTS.md. The sockets live here,
# so the realizer and the renderer stay free of them.
vagus_glob_sources(OUTPUTS_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/outputs/src)
add_library(vagus_outputs STATIC ${OUTPUTS_SOURCES})
target_include_directories(vagus_outputs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/outputs/include)
target_link_libraries(vagus_outputs PUBLIC vagus_server vagus_renderer PRIVATE PkgConfig::LIBLO)
vagus_target_defaults(vagus_outputs)

# vagus_stomp: BML over ActiveMQ's STOMP connector (--stomp); docs/BROKER.md.
add_subdirectory(stomp)

add_executable(vagusd ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(vagusd PRIVATE vagus_server vagus_http vagus_outputs vagus_stomp
                                     nlohmann_json::nlohmann_json)
# The control panel is served from the source tree (VAGUS_DEFAULT_WEB_ROOT, vagus_paths.h)
# unless --web-root or VAGUS_WEB_ROOT says otherwise (there is no install layout yet).
vagus_target_defaults(vagusd)

# vagus_server_render: the live renderer (RenderSink), kept apart so that vagus-send and the
# library tests need no GL.
file(GLOB_RECURSE SERVER_RENDER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/render/*.cpp)
add_library(vagus_server_render STATIC ${SERVER_RENDER_SOURCES})
# Its headers (render_sink.h, record_sink.h, speech_stream_sink.h, audio_out_sink.h) need the
# renderer or media, so they sit here, not in vagus_server's include folder.
target_include_directories(vagus_server_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/render/include)
target_link_libraries(vagus_server_render PUBLIC vagus_server vagus_renderer vagus_media)
vagus_target_defaults(vagus_server_render)
target_link_libraries(vagusd PRIVATE vagus_server_render)
