#version 450 core
// The hair's shells (HairPass): instance k of uShellCount is layer k, pushed out along the
// deformed normal from the roots (0) to the tips (1). The face's vertex block is filled so
// face.frag (VAGUS_HAIR) reads it as it does for the skin. The strands are lit here, per
// vertex: on llvmpipe every shell's pixels would otherwise pay the whole light loop, and a
// short crop's sheen is broad. The fibres' lighting is hair_light.glsl's (inserted by
// HairPass after the defines).

layout(location = 0) in vec3 aPosition;  // deformed, character space (metres)
layout(location = 1) in vec3 aNormal;    // deformed
layout(location = 3) in vec3 aRest;      // rest position: the strand pattern's space
layout(location = 7) in vec4 aStrand;    // comb direction in the rest pose, coverage
// Length (a fraction of uHairLength; 0: a brow, uBrowLength), lean, strand spacing
// (metres), the roots' shade.
layout(location = 8) in vec4 aShape;
// Metres: how deep the coarse facets this vertex is a corner of sink under the skin
// (HairPass, the live tier's coarse scalp; 0 elsewhere). Layer 0 rises by as much there, or
// the skin would show through the roots; the layers above stand millimetres clear of it.
layout(location = 12) in float aSag;

uniform mat4 uViewProj;
uniform mat4 uLightViewProj;
uniform float uShadowNormalOffset;
uniform float uHairLength;   // metres at the crown
uniform float uBrowLength;   // metres
uniform float uRootLift;     // metres: layer 0 above the skin
uniform int uShellCount;
uniform mat3 uHeadRotation;  // the comb turns with the head
uniform vec3 uHairColour;
uniform vec3 uCameraPos;
uniform vec3 uKeyDir, uKeyColour;
uniform vec3 uFillDir, uFillColour;
uniform vec3 uRimDir, uRimColour;
uniform float uEnvironment;
uniform sampler2D uShadowMap;  // variance shadow map (see face.frag)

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

out HairData {
  vec3 combRest;
  float coverage;
  float height;
  float len;
  float lean;       // distance along the skin per unit of height
  float cell;       // metres between strands
  float rootShade;  // layer 0's opacity at full coverage
  vec3 diffuse;
  vec3 specular;
} hOut;

// The key light's visibility: Chebyshev's bound on a coarse level of the blurred moments
// (the hair's shadow is soft; a vertex has no screen derivatives for the finer levels).
float key_visibility(vec4 shadowPos) {
  vec3 p = shadowPos.xyz / shadowPos.w * 0.5 + 0.5;
  if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0) return 1.0;
  vec2 m = textureLod(uShadowMap, p.xy, 1.0).rg;
  float variance = max(m.y - m.x * m.x, 2e-7);
  float d = p.z - m.x;
  return d <= 0.0 ? 1.0 : clamp((variance / (variance + d * d) - 0.35) / 0.65, 0.0, 1.0);
}

void main() {
  float h = float(gl_InstanceID) / float(max(uShellCount - 1, 1));
  vec3 n = normalize(aNormal);
  // Shorter toward the hairline, where the hair thins out.
  float len = (aShape.x > 0.0 ? aShape.x * uHairLength : uBrowLength) *
              sqrt(clamp(aStrand.w, 0.0, 1.0));
  vec3 p = aPosition + n * (uRootLift + (gl_InstanceID == 0 ? aSag : 0.0) + h * len);
  vOut.worldPos = p;
  vOut.normal = n;
  vOut.uv = vec2(0.0);
  vOut.rest = aRest;
  vOut.skin = vec4(0.0);
  vOut.tension = vec4(0.0);
  vOut.lip = 0.0;
  vOut.shadowPos = uLightViewProj * vec4(p + n * uShadowNormalOffset, 1.0);
  hOut.combRest = aStrand.xyz;
  hOut.coverage = aStrand.w;
  hOut.height = h;
  hOut.len = len;
  hOut.lean = aShape.y;
  hOut.cell = aShape.z;
  hOut.rootShade = aShape.w;

  vec3 tangent = normalize(uHeadRotation * aStrand.xyz * aShape.y + n);
  vec3 v = normalize(uCameraPos - p);
  // The TRT highlight takes the hair's hue at a steady brightness.
  vec3 hue = uHairColour / max(uHairColour.r + uHairColour.g + uHairColour.b, 1e-3);
  vec3 dirs[3] = vec3[3](uKeyDir, uFillDir, uRimDir);
  vec3 cols[3] = vec3[3](uKeyColour, uFillColour, uRimColour);
  vec3 diffuse, specular;
  hair_light(tangent, n, v, hue, key_visibility(vOut.shadowPos), dirs, cols, diffuse, specular);
  // The sky and the ground (face.frag's hemisphere), dimmed: the crop shades itself.
  vec3 sky = vec3(0.55, 0.62, 0.75), ground = vec3(0.32, 0.27, 0.23);
  hOut.diffuse = diffuse + 0.7 * mix(ground, sky, n.y * 0.5 + 0.5) * uEnvironment;
  hOut.specular = specular;
  gl_Position = uViewProj * vec4(p, 1.0);
}
