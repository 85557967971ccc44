# tests/media: the media library (AudioTrack, WAV, VideoWriter through ffmpeg) and the
# recorder RecordSink driven directly with fake frames; no GL context is made.
if(TARGET test_media)
  target_link_libraries(test_media PRIVATE vagus_media vagus_server_render)
endif()
