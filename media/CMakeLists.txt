# vagus_media: speech audio on the timeline (AudioTrack), WAV files, and MP4 recording through
# an ffmpeg child process (VideoWriter). No GL, no sockets; docs/RECORDING.md.
vagus_glob_sources(MEDIA_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src)
add_library(vagus_media STATIC ${MEDIA_SOURCES})
target_include_directories(vagus_media PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vagus_media PUBLIC vagus_realizer Threads::Threads)
vagus_target_defaults(vagus_media)
