#version 450 core
// Deferred skin, first pass: the skin's interpolated attributes into the G-buffer, so the
// expensive skin shading (face.frag with VAGUS_DEFERRED) runs once per covered pixel in a
// full-screen pass. llvmpipe shades a triangle in blocks of pixels; on a dense mesh most
// lanes of a block fall outside the triangle, and in a forward pass each pays the whole
// skin shader. Here they pay only these three stores (36 bytes; unpacked in face.frag).
in VertexData {
  vec3 worldPos;
  vec3 normal;
  vec2 uv;
  vec3 rest;
  vec4 skin;
  vec4 tension;
  float lip;
  vec4 shadowPos;
} vIn;

// RGBA32F: world position, u (full precision: the pore tile repeats 14 times across the UV).
layout(location = 0) out vec4 gPosition;
// RGBA32UI: v; the normal as halves; TensionMap stretch and compression, the CreaseField
// direction q (halves and 8-bit) and the blood perfusion.
layout(location = 1) out uvec4 gSurface;
// RGBA8: vermilion, curvature, cavity, eyebrow density (all 0..1).
layout(location = 2) out vec4 gSkin;

void main() {
  vec3 n = normalize(vIn.normal);
  if (!gl_FrontFacing) n = -n;
  gPosition = vec4(vIn.worldPos, vIn.uv.x);
  vec4 t = clamp(vIn.tension, vec4(0.0, 0.0, -1.0, -1.0), vec4(1.0));
  gSurface = uvec4(floatBitsToUint(vIn.uv.y), packHalf2x16(n.xy), packHalf2x16(vec2(n.z, t.w)),
                   packUnorm4x8(vec4(t.x, t.y, t.z * 0.5 + 0.5, vIn.skin.x)));
  gSkin = vec4(vIn.lip, vIn.skin.y, vIn.skin.z, vIn.skin.w);
}
