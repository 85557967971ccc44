#version 450 core
// Key-light shadow map: the skin seen from the light (orthographic). VAGUS_ALPHA_TEST: an
// alpha-masked part (hair cards), its base colour map's UV passed on for shadow.frag's test.
layout(location = 0) in vec3 aPosition;
uniform mat4 uLightViewProj;
#if defined(VAGUS_ALPHA_TEST)
layout(location = 2) in vec2 aUv;
layout(location = 10) in vec2 aUv1;
uniform mat3 uUvTransform;  // the base colour map's KHR_texture_transform
uniform int uBaseUv1;       // 1: the base colour map reads TEXCOORD_1
out vec2 vUv;
#endif
void main() {
#if defined(VAGUS_ALPHA_TEST)
  vUv = (uUvTransform * vec3(uBaseUv1 != 0 ? aUv1 : aUv, 1.0)).xy;
#endif
  gl_Position = uLightViewProj * vec4(aPosition, 1.0);
}
