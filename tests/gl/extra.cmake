# vagus-render end to end: a still of the built-in head with its sidecar, twice with the same
# seed (the bytes must match), and a short PNG sequence.
add_test(NAME vagus_render.still_is_deterministic
         COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:vagus_render>
                 -DOUT=${CMAKE_CURRENT_BINARY_DIR}/vagus_render_test
                 -P ${CMAKE_CURRENT_LIST_DIR}/vagus_render_check.cmake)
set_tests_properties(vagus_render.still_is_deterministic PROPERTIES LABELS gl TIMEOUT 300)

# vagus-render to MP4: ffprobe must count 20 frames of 64x64 in a 2 s video at 10 fps.
find_program(VAGUS_FFPROBE ffprobe)
find_program(VAGUS_FFMPEG ffmpeg)
if(VAGUS_FFPROBE AND VAGUS_FFMPEG)
  add_test(NAME vagus_render.mp4_frames_and_size
           COMMAND ${CMAKE_COMMAND} -DRENDER=$<TARGET_FILE:vagus_render> -DFFPROBE=${VAGUS_FFPROBE}
                   -DOUT=${CMAKE_CURRENT_BINARY_DIR}/vagus_render_mp4_test
                   -P ${CMAKE_CURRENT_LIST_DIR}/vagus_render_mp4_check.cmake)
  set_tests_properties(vagus_render.mp4_frames_and_size PROPERTIES LABELS gl TIMEOUT 300)
else()
  message(WARNING "ffmpeg/ffprobe not found: vagus_render.mp4_frames_and_size is not defined")
endif()

# surface_detail_test.cpp checks the renderer's private CPU helpers (CreaseField, vermilion).
target_include_directories(test_gl PRIVATE ${CMAKE_SOURCE_DIR}/renderer/src)
