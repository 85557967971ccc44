#version 450 core
// Variance shadow map: the first two moments of depth (Donnelly & Lauritzen 2006). The blur
// that follows makes them the mean and variance of the depth over the penumbra's footprint.
// VAGUS_ALPHA_TEST: texels of a masked part below its alphaCutoff cast nothing, as they are
// not drawn (face.frag).
#if defined(VAGUS_ALPHA_TEST)
in vec2 vUv;
uniform sampler2D uBaseColourMap;
uniform vec4 uBaseColour;
uniform float uAlphaCutoff;
#endif
out vec2 moments;
void main() {
#if defined(VAGUS_ALPHA_TEST)
  if (uBaseColour.a * texture(uBaseColourMap, vUv).a < uAlphaCutoff) discard;
#endif
  float z = gl_FragCoord.z;
  moments = vec2(z, z * z);
}
