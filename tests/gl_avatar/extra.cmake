# material_test.cpp checks the renderer's private CPU helpers too (uv_transform, the iris
# measured on an eye texture, has_own_hair).
target_include_directories(test_gl_avatar PRIVATE ${CMAKE_SOURCE_DIR}/renderer/src)
