#version 450 core
// FXAA (after Lottes' FXAA 3.11 "console" variant): one luma-edge blend on the resolved,
// tone-mapped image. Cheap: five taps per pixel plus two along the edge.
in vec2 vUv;
uniform sampler2D uImage;
uniform vec2 uTexel;  // 1 / size
out vec4 fragColour;

float luma(vec3 c) { return dot(c, vec3(0.299, 0.587, 0.114)); }

void main() {
  vec3 rgbM = texture(uImage, vUv).rgb;
  float lNW = luma(texture(uImage, vUv + vec2(-0.5, -0.5) * uTexel).rgb);
  float lNE = luma(texture(uImage, vUv + vec2(0.5, -0.5) * uTexel).rgb);
  float lSW = luma(texture(uImage, vUv + vec2(-0.5, 0.5) * uTexel).rgb);
  float lSE = luma(texture(uImage, vUv + vec2(0.5, 0.5) * uTexel).rgb);
  float lM = luma(rgbM);
  float lMin = min(lM, min(min(lNW, lNE), min(lSW, lSE)));
  float lMax = max(lM, max(max(lNW, lNE), max(lSW, lSE)));
  if (lMax - lMin < max(0.0312, lMax * 0.125)) {
    fragColour = vec4(rgbM, 1.0);
    return;
  }
  vec2 dir = vec2(-((lNW + lNE) - (lSW + lSE)), (lNW + lSW) - (lNE + lSE));
  float reduce = max((lNW + lNE + lSW + lSE) * 0.03125, 1.0 / 128.0);
  float scale = 1.0 / (min(abs(dir.x), abs(dir.y)) + reduce);
  dir = clamp(dir * scale, vec2(-8.0), vec2(8.0)) * uTexel;
  vec3 a = 0.5 * (texture(uImage, vUv - dir * (1.0 / 6.0)).rgb +
                  texture(uImage, vUv + dir * (1.0 / 6.0)).rgb);
  vec3 b = a * 0.5 + 0.25 * (texture(uImage, vUv - dir * 0.5).rgb +
                             texture(uImage, vUv + dir * 0.5).rgb);
  float lB = luma(b);
  fragColour = vec4((lB < lMin || lB > lMax) ? a : b, 1.0);
}
