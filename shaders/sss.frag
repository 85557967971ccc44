#version 450 core
// The still tier's subsurface scattering along one axis (SubsurfacePass, subsurface.h):
// Jimenez et al. 2015's separable kernel over the deferred skin's diffuse light. The taps are
// spaced in millimetres on the skin, so in pixels by the skin's distance. A tap off the skin,
// or on a surface well nearer or farther than a slant explains (the side of the nose over the
// cheek), counts as the centre, so light does not leak across silhouettes.
#ifndef VAGUS_SSS_SAMPLES
#define VAGUS_SSS_SAMPLES 17
#endif
uniform sampler2D uDiffuse;    // linear; alpha 1 on the skin, 0 elsewhere
uniform sampler2D uGPosition;  // the G-buffer's world position (DeferredSkin)
uniform vec2 uAxis;            // (1, 0) or (0, 1)
uniform vec4 uKernel[VAGUS_SSS_SAMPLES];  // RGB weight, offset in mm (tap 0: the centre)
uniform vec3 uCameraPos;
uniform float uPixelFootprint;  // a pixel's world size at unit distance
out vec4 fragColour;

void main() {
  ivec2 px = ivec2(gl_FragCoord.xy);
  ivec2 last = textureSize(uDiffuse, 0) - 1;
  vec4 centre = texelFetch(uDiffuse, px, 0);
  float dist = length(texelFetch(uGPosition, px, 0).xyz - uCameraPos);
  float mmPerPixel = max(dist * uPixelFootprint * 1000.0, 1e-4);
  vec3 sum = centre.rgb * uKernel[0].rgb;
  for (int i = 1; i < VAGUS_SSS_SAMPLES; ++i) {
    float mm = uKernel[i].w;
    ivec2 q = clamp(px + ivec2(round(uAxis * (mm / mmPerPixel))), ivec2(0), last);
    vec4 tap = texelFetch(uDiffuse, q, 0);
    float apartMm = abs(length(texelFetch(uGPosition, q, 0).xyz - uCameraPos) - dist) * 1000.0;
    // The same surface, seen at a slant, is up to a few times the offset nearer or farther;
    // another surface (the nose over the cheek) is centimetres away.
    float reach = abs(mm);
    float follow = tap.a < 0.5 ? 1.0 : smoothstep(1.5 * reach + 2.0, 3.0 * reach + 6.0, apartMm);
    // A select, not a mix: an unusable tap must not reach the sum even as 0 * its value.
    sum += (follow >= 1.0 ? centre.rgb : mix(tap.rgb, centre.rgb, follow)) * uKernel[i].rgb;
  }
  fragColour = vec4(sum, 1.0);
}
