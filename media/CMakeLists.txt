# vagus_media: speech audio on the timeline (AudioTrack), WAV files, and MP4 recording through
# an ffmpeg child process (VideoWriter). No GL, no sockets; docs/RECORDING.md.
vagus_glob_sources(MEDIA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_media STATIC ${MEDIA_SOURCES})
target_include_directories(vagus_media PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_media PUBLIC vagus_realizer Threads::Threads)
vagus_target_defaults(vagus_media)

# The recorder in vagusd (server/render/record_sink.cpp), vagus-render's MP4 output and the
# media benchmark use this library; those targets are defined in folders read after this one,
# so the links are made once the whole tree has been read.
function(vagus_media_link_users)
  if(TARGET vagus_server_render)
    target_link_libraries(vagus_server_render PUBLIC vagus_media)
  endif()
  if(TARGET vagus_render)
    target_link_libraries(vagus_render PRIVATE vagus_media)
  endif()
  if(TARGET bench_media)
    target_link_libraries(bench_media PRIVATE vagus_media vagus_server_render)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL vagus_media_link_users)
