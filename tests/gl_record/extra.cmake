# tests/gl_record: vagus-render end to end with speech: the MP4 carries the speech audio.
# It renders (llvmpipe), so it lives in a gl_ folder the sanitizer tree skips.
if(TARGET test_gl_record)
  add_dependencies(test_gl_record vagus_render)
  target_link_libraries(test_gl_record PRIVATE vagus_media)
endif()
