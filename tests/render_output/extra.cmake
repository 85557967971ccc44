# The interlaced-PNG test writes its file with libpng itself.
if(TARGET test_render_output)
  target_link_libraries(test_render_output PRIVATE vagus_image PNG::PNG)
endif()
