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
in vec3 vFolds;  // the habitual folds: q, depth

// RGBA32UI: v; the normal (octahedral, 16-bit each); the habitual folds' q and depth and the
// CreaseField's q.y; TensionMap stretch and compression, the CreaseField's q.x and the blood
// perfusion (8-bit each).
layout(location = 1) out uvec4 gSurface;
// RGBA8: vermilion, curvature, cavity, eyebrow density (all 0..1).
layout(location = 2) out vec4 gSkin;

// A unit vector on the octahedron, folded into the unit square (face.frag: oct_decode).
vec2 oct_encode(vec3 n) {
  n /= abs(n.x) + abs(n.y) + abs(n.z);
  vec2 e = n.xy;
  if (n.z < 0.0) e = (1.0 - abs(n.yx)) * vec2(e.x >= 0.0 ? 1.0 : -1.0, e.y >= 0.0 ? 1.0 : -1.0);
  return e;
}

void main() {
  vec3 n = normalize(vIn.normal);
  if (!gl_FrontFacing) n = -n;
  gPosition = vec4(vIn.worldPos, vIn.uv.x);
  vec4 t = clamp(vIn.tension, vec4(0.0, 0.0, -1.0, -1.0), vec4(1.0));
  vec3 folds = clamp(vFolds, vec3(-1.0, -1.0, 0.0), vec3(1.0));
  gSurface = uvec4(floatBitsToUint(vIn.uv.y), packSnorm2x16(oct_encode(n)),
                   packUnorm4x8(vec4(folds.xy * 0.5 + 0.5, folds.z, t.w * 0.5 + 0.5)),
                   packUnorm4x8(vec4(t.x, t.y, t.z * 0.5 + 0.5, vIn.skin.x)));
  gSkin = vec4(vIn.lip, vIn.skin.y, vIn.skin.z, vIn.skin.w);
}
