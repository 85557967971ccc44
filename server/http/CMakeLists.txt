# vagus_http: the daemon's HTTP side (frames, MJPEG, status, POST /bml, WebSocket), a library
# with hooks so that it knows no realizer; docs/HTTP.md.
vagus_glob_sources(HTTP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR})
add_library(vagus_http STATIC ${HTTP_SOURCES})
target_include_directories(vagus_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../include)
# vagus_renderer is public: vagus/http/live_frame.h wraps its Frame, and its image_io encodes
# stills and streams straight from the shared pixels (the span overloads).
target_link_libraries(vagus_http PUBLIC Boost::headers Threads::Threads vagus_renderer
                      PRIVATE nlohmann_json::nlohmann_json)
target_compile_definitions(vagus_http PUBLIC BOOST_ASIO_NO_DEPRECATED)
vagus_target_defaults(vagus_http)

# bench/http.cpp measures this library; bench/ is configured after server/, so the link is
# added once every directory has been read.
function(vagus_link_http_bench)
  if(TARGET bench_http)
    target_link_libraries(bench_http PRIVATE vagus_http)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL vagus_link_http_bench)
