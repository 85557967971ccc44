#version 450 core
// One triangle covering the viewport; no vertex buffer.
out vec2 vUv;
void main() {
  vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
  vUv = p;
  gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
#if defined(VAGUS_DEFERRED)
  // Deferred skin: just in front of the far plane, drawn with GL_GREATER against the
  // G-buffer's depth, so the early depth test leaves only pixels the skin covers.
  gl_Position.z = 0.99999;
#endif
}
