#version 450 core
// Every surface of the head: skin, eyes, mouth. Positions and normals come from the CPU rig
// each frame; the rest position, generated skin attributes and UVs are static.

layout(location = 0) in vec3 aPosition;  // deformed, character space (metres)
layout(location = 1) in vec3 aNormal;    // deformed
layout(location = 2) in vec2 aUv;
layout(location = 3) in vec3 aRest;      // rest position: eye-local and mouth-depth lookups
layout(location = 4) in vec4 aSkin;      // perfusion, curvature (0..1), cavity, eyebrow
layout(location = 5) in vec4 aTension;   // TensionMap stretch, compression (0..1); CreaseField q
layout(location = 6) in float aLip;      // vermilion of the lips, 0..1
// How much of the face region a vertex is in (Anatomy::faceWeight; 1 on a Skin part when
// none was found): the physiology on a textured skin (face.frag, VAGUS_MATERIAL).
layout(location = 9) in float aFaceWeight;
layout(location = 10) in vec2 aUv1;  // TEXCOORD_1 (a copy of aUv where there is none)
// The habitual folds (habitual_folds.h): the fine lines' direction q and depth, static.
layout(location = 11) in vec3 aFolds;

uniform mat4 uViewProj;
uniform mat4 uLightViewProj;
uniform float uShadowNormalOffset;  // metres along the normal for the shadow lookup

out VertexData {
  vec3 worldPos;
  vec3 normal;
  vec2 uv;
  vec3 rest;
  vec4 skin;
  vec4 tension;
  float lip;
  vec4 shadowPos;
} vOut;
out float vFaceWeight;
out vec2 vUv1;
out vec3 vFolds;

void main() {
  vOut.worldPos = aPosition;
  vOut.normal = aNormal;
  vOut.uv = aUv;
  vOut.rest = aRest;
  vOut.skin = aSkin;
  vOut.tension = aTension;
  vOut.lip = aLip;
  vFaceWeight = aFaceWeight;
  vUv1 = aUv1;
  vFolds = aFolds;
  // Normal offset: look the shadow up a little off the surface (no acne, no bias peter-panning).
  vOut.shadowPos = uLightViewProj * vec4(aPosition + normalize(aNormal) * uShadowNormalOffset, 1.0);
  gl_Position = uViewProj * vec4(aPosition, 1.0);
}
