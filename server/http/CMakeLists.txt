# vagus_http: the daemon's HTTP side (frames, MJPEG, status, POST /bml, WebSocket), a library
# with hooks so that it knows no realizer; docs/HTTP.md.
vagus_glob_sources(HTTP_SOURCES ${CMAKE_CURRENT_SOURCE_DIR})
add_library(vagus_http STATIC ${HTTP_SOURCES})
target_include_directories(vagus_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# vagus_image is public: vagus/http/live_frame.h wraps the renderer's Image (vagus_core), and
# image_io encodes stills and streams straight from the shared pixels (the span overloads).
# The renderer itself is not linked: HTTP serves frames, it does not draw them.
target_link_libraries(vagus_http PUBLIC vagus_asio vagus_image
                      PRIVATE nlohmann_json::nlohmann_json)
vagus_target_defaults(vagus_http)
