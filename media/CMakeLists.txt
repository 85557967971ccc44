# vagus_media: speech audio on the timeline (AudioTrack), WAV files, and MP4 recording through
# an ffmpeg child process (VideoWriter). No GL, no sockets; docs/RECORDING.md.
vagus_glob_sources(MEDIA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_media STATIC ${MEDIA_SOURCES})
target_include_directories(vagus_media PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_media PUBLIC vagus_realizer Threads::Threads)
vagus_target_defaults(vagus_media)

# Its users (vagus_server_render, vagus-render, vagus_grid) are in folders read after this
# one and link it themselves; bench/ is read last, so its link waits for the whole tree.
function(vagus_media_link_bench)
  if(TARGET bench_media)
    target_link_libraries(bench_media PRIVATE vagus_media vagus_server_render)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL vagus_media_link_bench)
