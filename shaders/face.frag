#version 450 core
// Shading of every head material. The renderer compiles this file with one of VAGUS_SKIN,
// VAGUS_EYE, VAGUS_MOUTH (teeth, tongue, mouth socket, generic) or VAGUS_DEBUG defined, the
// eye's and the mouth's once per material (VAGUS_PART, its number): llvmpipe executes both
// sides of every branch, so each variant carries only its own material's code. Without
// VAGUS_PART the material is the uniform uMaterial. Without a define (the lint) everything
// compiles. VAGUS_SKIN with VAGUS_DEFERRED is the deferred skin: the same skin
// code in a full-screen pass, its inputs read from the G-buffer (skin_gbuffer.frag).
// Linear workflow: all colours are linear; ACES tone mapping and sRGB encoding happen at the
// end of this shader.
//
// Skin: albedo from melanin, generated albedo variation and a blood perfusion map, shifted by
// the skinTone effector (hemoglobin: redder when flushed, desaturated yellow-grey when pale);
// diffuse through a pre-integrated skin LUT (Penner 2011) indexed by N.L and curvature;
// GGX specular; pores, wrinkles (TensionMap compression), sweat and tears perturb the normal
// by surface gradients (Mikkelsen 2010), so no tangents are needed.
//
// VAGUS_MATERIAL: an imported avatar's textured materials (Generic, Hair, Eyeball; with
// VAGUS_SKIN as well, a Skin with a base colour texture), glTF's metallic-roughness model with
// hair_light.glsl inserted before this file's body (the hair cards' lighting).

// (The lint of everything leaves VAGUS_MATERIAL out: it needs hair_light.glsl, linted apart.)
#if !defined(VAGUS_SKIN) && !defined(VAGUS_EYE) && !defined(VAGUS_MOUTH) && \
    !defined(VAGUS_DEBUG) && !defined(VAGUS_HAIR) && !defined(VAGUS_MATERIAL)
#define VAGUS_SKIN
#define VAGUS_EYE
#define VAGUS_MOUTH
#define VAGUS_DEBUG
#define VAGUS_HAIR
#endif

#if defined(VAGUS_DEFERRED)
// Deferred skin (with VAGUS_SKIN): a full-screen pass over the G-buffer that
// skin_gbuffer.frag wrote; vIn is filled from it at the start of main().
struct VertexData {
  vec3 worldPos;
  vec3 normal;
  vec2 uv;
  vec3 rest;
  vec4 skin;
  vec4 tension;
  float lip;
  vec4 shadowPos;
};
VertexData vIn;
uniform sampler2D uGPosition, uGSkin;  // see skin_gbuffer.frag
uniform usampler2D uGSurface;
uniform float uShadowNormalOffset;  // metres along the normal for the shadow lookup
uniform mat4 uLightViewProj;
uniform float uPixelFootprint;      // world size of one pixel at unit distance (tan(fov/2)*2/h)
vec3 foldsIn = vec3(0.0);
// skin_gbuffer.frag's oct_encode, reversed.
vec3 oct_decode(vec2 e) {
  vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
  float t = max(-n.z, 0.0);
  n.xy += vec2(n.x >= 0.0 ? -t : t, n.y >= 0.0 ? -t : t);
  return normalize(n);
}
#else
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
// The habitual folds (habitual_folds.h): the fine lines' direction q and depth.
in vec3 vFolds;
#define foldsIn vFolds
#endif

#if defined(VAGUS_HAIR)
// The hair's shells (hair.vert, HairPass).
in HairData {
  vec3 combRest;
  float coverage;
  float height;
  float len;
  float lean;     // distance along the skin per unit of height
  float cell;     // metres between strands
  float rootShade;  // layer 0's opacity at full coverage
  vec3 diffuse;   // the lights and the sky on a unit albedo
  vec3 specular;  // the highlights
} hIn;
uniform vec3 uHairColour;  // linear
uniform sampler3D uStrandField;   // make_strand_field, texture unit 4
uniform float uStrandFieldCells;  // lattice cells per tile of it
#endif

// MaterialKind (vagus/character.h), in order.
const int kSkin = 0;
const int kMouthSocket = 1;
const int kGumsTongue = 2;
const int kTeeth = 3;
const int kSclera = 4;
const int kIris = 5;
const int kLacrimalFluid = 6;
const int kEyeBlend = 7;
const int kEyeOcclusion = 8;
const int kEyelashes = 9;
const int kGeneric = 10;
const int kHair = 11;
const int kEyeball = 12;

uniform int uMaterial;
// Whether this fragment is of material k: a constant in a one-material variant, so the other
// materials' branches fold away at compile time.
#if defined(VAGUS_PART)
#define IS_PART(k) (VAGUS_PART == (k))
#else
#define IS_PART(k) (uMaterial == (k))
#endif
uniform vec4 uBaseColour;        // material's own colour (Generic), linear
uniform float uRoughness;
uniform int uDebugView;          // 0 shaded, 1 material id, 2 normals

uniform vec3 uCameraPos;
uniform vec3 uKeyDir, uKeyColour;
uniform vec3 uFillDir, uFillColour;
uniform vec3 uRimDir, uRimColour;
uniform float uEnvironment;
uniform float uExposure;

uniform sampler2D uSkinLut;      // pre-integrated diffuse: x = N.L*0.5+0.5, y = curvature
uniform sampler2D uDetail;       // R albedo noise, G pore height, B wrinkle ridges, A veins
uniform sampler2D uSweatTear;    // R tears, G sweat (FaceState::sweatTear)
uniform sampler2D uShadowMap;    // variance shadow map: blurred (z, z^2) from the key light
uniform float uShadowTexel;
uniform float uShadowDepthRange;  // metres per unit of the shadow map's depth
uniform float uShadowSoftness;    // sigma of the map's blur, metres
uniform float uShadowTexelWorld;  // one texel of level 0, metres

uniform float uMelanin;          // 0 very light .. 1 very dark
uniform float uSkinTone;         // effector: 0 pale, 0.5 neutral, 1 flushed
uniform float uPerfusionGain;
uniform float uPoreStrength;
uniform float uWrinkleStrength;
uniform float uFineLines;  // SkinDesc::fineLines
uniform float uDetailScale;      // UV repeats of the pore tile

uniform float uPupil;            // effector 0..1
uniform float uPupilRadius;      // metres, in the iris plane of the rest mesh
uniform float uIrisRadius;       // metres
uniform float uScleraRedness;    // effector 0..1
uniform float uTearLine;         // effector: reflectivity of the lacrimal fluid
uniform vec3 uEyeCentreLeft, uEyeCentreRight;  // rest positions
uniform float uEyeRadius;        // metres, the fitted eyeball sphere (left; the eyes match)
const float kLashRootRadii = 1.07;  // the lid margin, in eyeball radii from the eye centre
uniform vec3 uEyeCentreWorldLeft, uEyeCentreWorldRight;  // deformed (head pose)
uniform vec3 uIrisCentreLeft, uIrisCentreRight;  // rest, on each iris's optical axis
uniform float uIrisPlane;  // rest z of the iris plane before the eye centre (0: the surface)
uniform int uEyeCoat;           // 1: the Sclera mesh is a clear coat over an eyeball (ICT)
uniform vec2 uMouthDepth;        // rest z of the mouth's back and front (teeth, tongue AO)

layout(location = 0) out vec4 fragColour;
#if defined(VAGUS_SSS)
// The still tier's deferred skin (with VAGUS_DEFERRED): the diffuse light into fragColour and
// the specular here, both linear and before tone mapping; SubsurfacePass scatters the first
// and VAGUS_SSS_COMPOSITE adds them.
layout(location = 1) out vec4 fragSpecular;
#endif
#if defined(VAGUS_SSS_COMPOSITE)
uniform sampler2D uSssDiffuse, uSssSpecular;
#endif

const float kPi = 3.14159265;

vec3 aces(vec3 x) {
  // Narkowicz's fit of the ACES RRT+ODT.
  return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 encode_srgb(vec3 c) {
  // The sRGB curve's power segment through three square roots (Taylor's fit, within one
  // 8-bit step of 1.055 c^(1/2.4) - 0.055): llvmpipe's pow costs a log2 and an exp2.
  vec3 s1 = sqrt(c), s2 = sqrt(s1), s3 = sqrt(s2);
  vec3 power = 0.585122381 * s1 + 0.783140355 * s2 - 0.368262736 * s3;
  return mix(c * 12.92, power, step(0.0031308, c));
}

// Perturbs n by a height field h (metres-ish) through screen-space surface gradients.
vec3 bump(vec3 n, float h) {
  vec3 dpdx = dFdx(vIn.worldPos), dpdy = dFdy(vIn.worldPos);
  vec3 r1 = cross(dpdy, n), r2 = cross(n, dpdx);
  float det = dot(dpdx, r1);
  vec3 grad = sign(det) * (dFdx(h) * r1 + dFdy(h) * r2);
#if defined(VAGUS_DEFERRED)
  // A 2x2 quad of the G-buffer can straddle a discontinuity (a silhouette, the nose over the
  // cheek, a UV seam), where the differences are not a surface gradient: there the pixel
  // keeps its smooth normal. Along one surface a pixel spans about uPixelFootprint * distance
  // (more at grazing angles, hence the factor 8) and the UV moves by far less than 0.02.
  float reach = 8.0 * uPixelFootprint * distance(uCameraPos, vIn.worldPos);
  vec2 duv = max(abs(dFdx(vIn.uv)), abs(dFdy(vIn.uv)));
  bool surface = max(length(dpdx), length(dpdy)) < reach && max(duv.x, duv.y) < 0.02;
  grad *= surface ? 1.0 : 0.0;
#endif
  return normalize(abs(det) * n - grad);
}

// The key light is a softbox, not a point: a shadow's penumbra widens with the distance
// from the occluder (sigma = uKeySpread * distance, LightRig::keySpread), so the nose's
// shadow stays crisp and the jaw's on the neck turns into a broad gradient.
uniform float uKeySpread;  // radians
const float kWideShadowLod = 4.0;  // the widest penumbra's mip level: 16 texels, 32 mm at 256²

// Chebyshev's upper bound on the lit fraction of a footprint with moments m at depth z;
// exact for one occluder over one receiver. The low end is cut to curb light bleeding.
float chebyshev(vec2 m, float z) {
  float variance = max(m.y - m.x * m.x, 2e-7);
  float d = z - m.x;
  float pmax = variance / (variance + d * d);
  return d <= 0.0 ? 1.0 : clamp((pmax - 0.35) / 0.65, 0.0, 1.0);
}

float shadow_factor() {
  vec3 p = vIn.shadowPos.xyz / vIn.shadowPos.w * 0.5 + 0.5;
  if (p.x <= 0.0 || p.x >= 1.0 || p.y <= 0.0 || p.y >= 1.0 || p.z >= 1.0) return 1.0;
  // The blurred map (level 0) gives the mean occluder depth over the footprint (Yang et al.
  // 2010: (mean - pmax z) / (1 - pmax)), hence the distance light travels past the occluder
  // and the penumbra's wanted sigma.
  vec2 m = textureLod(uShadowMap, p.xy, 0.0).rg;
  float variance = max(m.y - m.x * m.x, 2e-7);
  float d = p.z - m.x;
  float pmax = variance / (variance + d * d);
  float blocker = (m.x - pmax * p.z) / max(1.0 - pmax, 1e-4);
  float dist = max(p.z - blocker, 0.0) * uShadowDepthRange;
  float sigma = uKeySpread * dist;
  // Two levels, not a per-pixel one (a per-pixel level makes llvmpipe filter lane by lane):
  // the blurred map, and kWideShadowLod, whose texels add about half their width of sigma;
  // the lit fractions are blended by how much of that extra blur is wanted.
  float wide = 0.5 * uShadowTexelWorld * exp2(kWideShadowLod);
  float extra = sqrt(max(sigma * sigma - uShadowSoftness * uShadowSoftness, 0.0));
  float t = clamp(extra / wide, 0.0, 1.0);
  float near = clamp((pmax - 0.35) / 0.65, 0.0, 1.0);
#if defined(VAGUS_STILL)
  // The still tier: the level whose texels add the wanted blur, per pixel (trilinear).
  float lod = clamp(log2(max(extra / (0.5 * uShadowTexelWorld), 1.0)), 0.0, kWideShadowLod);
  return d <= 0.0 ? 1.0 : chebyshev(textureLod(uShadowMap, p.xy, lod).rg, p.z);
#else
  float far = chebyshev(textureLod(uShadowMap, p.xy, kWideShadowLod).rg, p.z);
  return d <= 0.0 ? 1.0 : mix(near, far, t);
#endif
}

float ggx_specular(vec3 n, vec3 v, vec3 l, float roughness, float f0) {
  vec3 h = normalize(v + l);
  float nl = max(dot(n, l), 0.0), nv = max(dot(n, v), 1e-3), nh = max(dot(n, h), 0.0);
  float a = roughness * roughness, a2 = a * a;
  float q = nh * nh * (a2 - 1.0) + 1.0;
  float d = a2 / (kPi * q * q);
  float k = a * 0.5;
  float g = nv / (nv * (1.0 - k) + k) * (nl / (nl * (1.0 - k) + k));
  float m = 1.0 - max(dot(v, h), 0.0), m2 = m * m;
  float f = f0 + (1.0 - f0) * m2 * m2 * m;  // Schlick
  return d * g * f / max(4.0 * nv, 1e-3);  // the nl of the integral is in g's numerator
}

vec3 hemisphere(vec3 n) {
  vec3 sky = vec3(0.55, 0.62, 0.75), ground = vec3(0.32, 0.27, 0.23);
  return mix(ground, sky, n.y * 0.5 + 0.5) * uEnvironment;
}

// Skin albedo before the moment's blood flow: melanin, then natural variation.
vec3 melanin_albedo(float m) {
  vec3 light = vec3(0.66, 0.41, 0.30);
  vec3 medium = vec3(0.40, 0.20, 0.11);
  vec3 dark = vec3(0.10, 0.045, 0.025);
  return m < 0.5 ? mix(light, medium, m * 2.0) : mix(medium, dark, m * 2.0 - 1.0);
}

// At the skinTone effector's value `tone`.
vec3 skin_albedo_toned(float perfusion, float noise, float tone) {
  vec3 albedo = melanin_albedo(clamp(uMelanin, 0.0, 1.0));
  albedo *= 0.94 + 0.12 * noise;
  // Resting blood perfusion reddens cheeks, nose, lips and ears a little.
  albedo *= mix(vec3(1.0), vec3(1.15, 0.74, 0.72), perfusion * 0.85);
  float t = clamp(tone, 0.0, 1.0) - 0.5;
  float flush = max(t, 0.0) * 2.0, pale = max(-t, 0.0) * 2.0;
  // Flushing: more oxygenated hemoglobin, a multiplicative red shift so it shows on dark skin.
  albedo *= mix(vec3(1.0), vec3(1.22, 0.66, 0.64), flush * (0.35 + 0.65 * perfusion));
  // Pallor: less blood; the colour falls toward a desaturated yellow-grey.
  float lum = dot(albedo, vec3(0.2126, 0.7152, 0.0722));
  vec3 sallow = lum * vec3(1.10, 1.02, 0.80);
  albedo = mix(albedo, sallow, pale * (0.45 + 0.55 * perfusion) * 0.85);
  return albedo;
}

vec3 skin_albedo(float perfusion, float noise) {
  return skin_albedo_toned(perfusion, noise, uSkinTone);
}

// Wrinkle creases across the direction of compression. q: the CreaseField's doubled-angle
// vector (cos 2a, sin 2a) * anisotropy of the compression direction a in UV space. Four
// stripe sets (0, 45, 90, 135 degrees) are blended by how close each is to a, which keeps the
// lines straight where a varies (a stripe phase along a varying direction would bend).
// Falls back to the detail texture's fixed creases where the compression is isotropic.
// `cycles`: valleys per UV unit.
float crease_height(vec2 uv, vec2 q, float fallback, float wobble, float cycles) {
  float aniso = length(q);
  if (aniso < 1e-3) return fallback;
  vec2 qn = q / aniso;
  const vec2 dirs[4] = vec2[4](vec2(1.0, 0.0), vec2(0.70711, 0.70711), vec2(0.0, 1.0),
                               vec2(-0.70711, 0.70711));
  const vec2 doubled[4] = vec2[4](vec2(1.0, 0.0), vec2(0.0, 1.0), vec2(-1.0, 0.0),
                                  vec2(0.0, -1.0));
  float sum = 0.0, weights = 1e-4;
  for (int k = 0; k < 4; ++k) {
    float w = max(dot(qn, doubled[k]), 0.0);
    w *= w;
    // Height varies along the compression: valleys 1/20 UV apart, each a smooth bump of
    // half the period (a polynomial of the phase: llvmpipe's cos is several times dearer).
    float t = fract(dot(uv, dirs[k]) * cycles + wobble * 0.8) - 0.5;
    float valley = max(1.0 - 16.0 * t * t, 0.0);
    sum += w * valley * valley;
    weights += w;
  }
  return mix(fallback, sum / weights, smoothstep(0.05, 0.35, aniso));
}

struct Surface {
  vec3 albedo;
  vec3 n;         // shading normal (detail)
  vec3 nDiffuse;  // smooth normal for subsurface diffuse
  float roughness;
  float f0;
  float specular; // scale
  float cavity;   // ambient occlusion
};

// The key light's visibility at this fragment, left by shade(); and how much of the softbox's
// reflection a wet eye surface shows (see main).
float keyVisibility = 1.0;
float catchLight = 0.0;
// shade()'s result in its two parts (VAGUS_SSS scatters the diffuse alone).
vec3 shadedDiffuse = vec3(0.0), shadedSpecular = vec3(0.0);
// The specular's colour: a metal's base colour (VAGUS_MATERIAL), white for everything else.
vec3 specularTint = vec3(1.0);

// teeth: enamel (see main); interior: inside the mouth, where s.cavity also stands for the
// lips and cheeks that hide the lights.
vec3 shade(Surface s, float curvature, bool teeth, bool interior) {
  vec3 v = normalize(uCameraPos - vIn.worldPos);
  float sh = shadow_factor();
  keyVisibility = sh;
  vec3 dirs[3] = vec3[3](uKeyDir, uFillDir, uRimDir);
  vec3 cols[3] = vec3[3](uKeyColour, uFillColour, uRimColour);
  vec3 diffuse = vec3(0.0), spec = vec3(0.0);
#if defined(VAGUS_SKIN) && !defined(VAGUS_EYE)
  // Red penumbrae: light scattered past the key light's shadow edge (approximates
  // pow(sh, (0.55, 1.1, 1.3)) without pow).
  vec3 penumbra = clamp(vec3(sh * (2.0 - sh) * 0.75 + sh * 0.25, sh, sh * sh * 0.4 + sh * 0.6),
                        0.0, 1.0);
#endif
  for (int i = 0; i < 3; ++i) {
    vec3 l = dirs[i];
    float visibility = i == 0 ? sh : 1.0;
    vec3 d;
#if defined(VAGUS_SKIN) && !defined(VAGUS_EYE)
    // Light bleeding past the terminator: the pre-integrated profile for the key light; the
    // fill and rim take a red-weighted wrap (the profile's shape at low curvature) instead
    // of two more LUT fetches.
    float nl = dot(s.nDiffuse, l);
    if (i == 0) {
      d = texture(uSkinLut, vec2(nl * 0.5 + 0.5, curvature)).rgb * penumbra;
    } else {
      vec3 wrap = vec3(0.30, 0.12, 0.08);
      d = clamp((vec3(nl) + wrap) / (1.0 + wrap), 0.0, 1.0);
      d *= d;
    }
#else
    float nl = dot(s.nDiffuse, l);
    float halfLambert = clamp(nl * 0.5 + 0.5, 0.0, 1.0);
    // Light that reaches a tooth scatters through the enamel and dentin into its shadowed
    // part, so the lips' shadow on the teeth is shallower than on the gums.
    if (teeth && i == 0) visibility = 0.3 + 0.7 * visibility;
    if (interior) visibility *= s.cavity;
    d = vec3(teeth ? halfLambert * halfLambert : max(nl, 0.0)) * visibility;
#endif
    diffuse += d * cols[i];
    // The fill is broad and low: its highlight is left out (a GGX evaluation per pixel).
    if (i != 1) spec += ggx_specular(s.n, v, l, s.roughness, s.f0) * cols[i] * visibility;
  }
  vec3 ambient = hemisphere(s.nDiffuse);
  // Deep in the mouth the surroundings are the mouth's own pink tissue, not the sky: the
  // ambient turns toward its colour (at the hemisphere's brightness) as the cavity closes,
  // which keeps the side teeth from taking the sky's blue-grey.
  if (interior)
    ambient = mix(dot(ambient, vec3(0.2126, 0.7152, 0.0722)) * vec3(1.40, 0.90, 0.80), ambient,
                  s.cavity);
  ambient *= s.cavity;
  vec3 r = reflect(-v, s.n);
  float nv = max(dot(s.n, v), 0.0);
  float c = 1.0 - nv, c2 = c * c;
  float fres = s.f0 + (1.0 - s.f0) * c2 * c2 * c;
  float specOcclusion = s.cavity;
#if defined(VAGUS_SKIN) && !defined(VAGUS_EYE)
  // Specular occlusion (Lagarde and de Rousiers 2014), the cavity standing for the ambient
  // occlusion: in a crease, a fold or a pore the surroundings hide the lights' and the sky's
  // reflections, more the more grazing the view and the rougher the skin.
  specOcclusion = clamp(pow(nv + s.cavity, exp2(-16.0 * s.roughness - 1.0)) - 1.0 + s.cavity,
                        0.0, 1.0);
  spec *= specOcclusion;
#endif
  vec3 envSpec = hemisphere(r) * fres * (1.0 - s.roughness) * specOcclusion;
  if (interior) spec *= s.cavity;  // the lips hide the lights' reflections too
  shadedDiffuse = s.albedo * (diffuse + ambient);
  shadedSpecular = (spec + envSpec) * s.specular * specularTint;
  return shadedDiffuse + shadedSpecular;
}

vec3 eye_local(out bool left) {
  left = vIn.rest.x > 0.0;  // +X is the character's left
  return vIn.rest - (left ? uEyeCentreLeft : uEyeCentreRight);
}

#if defined(VAGUS_EYE)
// A direction in the frame of one surface's screen derivatives (ax, ay) carried into the
// frame of another's (bx, by): the deformed and the rest positions of an eyeball, which
// moves rigidly, so this is its rotation (or the inverse) with no uniform for it.
vec3 carry(vec3 v, vec3 ax, vec3 ay, vec3 bx, vec3 by) {
  vec3 an = cross(ax, ay);
  vec3 r1 = cross(ay, an), r2 = cross(an, ax);
  return (dot(v, r1) * bx + dot(v, r2) * by + dot(v, an) * cross(bx, by)) /
         max(dot(an, an), 1e-30);
}

// Widens a small roughness by the normal's change across the pixel (Kaplanyan et al. 2016),
// so a sharp highlight on a few pixels of cornea fades instead of flickering.
float specular_aa(vec3 n, float roughness) {
  vec3 dn = fwidth(n);
  float a2 = roughness * roughness + min(2.0 * dot(dn, dn), 0.25);
  return sqrt(a2);
}

const float kCorneaRadii = 0.65;   // 7.8 mm on a 12 mm eyeball
const float kChamberRadii = 0.2;   // the anterior chamber's depth at the pupil, about 2.4 mm
const float kLimbalRing = 0.9;     // how dark the ring at the iris's edge is (young eyes: 1)
const float kCatchLight = 0.6;     // the softbox's reflected radiance per unit of key colour
#endif

// About the iris's optical axis (+z): the iris and limbus patterns are drawn in this frame.
vec3 iris_local(out bool left) {
  left = vIn.rest.x > 0.0;
  return vIn.rest - (left ? uIrisCentreLeft : uIrisCentreRight);
}

// On an eyeball that carries both the iris and the sclera (ICT-FaceKit's inner sphere),
// whether this fragment lies outside the iris.
bool eyeball_is_sclera() {
  if (uEyeCoat == 0) return false;
  bool left;
  vec3 local = iris_local(left);
  return length(local.xy) > uIrisRadius;
}

// The sclera: white, reddened and veined toward the periphery by scleraRedness, a darker
// limbus at the cornea's edge. Sets the surface's gloss too.
// Where the caruncle begins, in iris radii from the iris centre toward the nose: the sclera's
// medial end on ICT-FaceKit; the tear film's mesh covers the inner canthus beyond it.
const float kCaruncleStart = 1.85;
// The caruncle's moist pink, redder with an injected sclera (linear).
vec3 caruncle_colour(float redness) {
  return mix(vec3(0.34, 0.11, 0.10), vec3(0.38, 0.06, 0.05), redness);
}
float medial_iris_radii(vec3 local, bool left) {
  return (left ? -local.x : local.x) / max(uIrisRadius, 1e-5);
}
vec3 sclera_colour(inout Surface s) {
  bool left;
  vec3 local = iris_local(left);
  float ring = length(local.xy);
  float front = local.z > 0.0 ? 1.0 : 0.0;
  float corneaEdge = uIrisRadius * 1.02;
  vec4 fine = texture(uDetail, vIn.uv * 4.0);
  float r = clamp(uScleraRedness, 0.0, 1.0);
  float periphery = clamp(smoothstep(uIrisRadius * 1.15, uIrisRadius * 2.0, ring) +
                          (1.0 - front), 0.0, 1.0);
  float veins = smoothstep(0.55, 0.9, fine.a);
  float red = smoothstep(0.3, 1.0, r);
  // Below neutral the sclera pales toward blue-white; above it a diffuse pink, then veins.
  vec3 white = mix(vec3(0.58, 0.60, 0.64), vec3(0.58, 0.53, 0.48), smoothstep(0.0, 0.6, r));
  float spread = 0.6 + 0.4 * periphery;  // injection is strongest away from the cornea
  vec3 col = mix(white, vec3(0.62, 0.16, 0.13), red * 0.7 * spread);
  col = mix(col, vec3(0.36, 0.02, 0.02), veins * spread * (0.1 + 0.85 * red));
  col *= mix(0.55, 1.0, smoothstep(corneaEdge, corneaEdge * 1.3, ring) + (1.0 - front));
  // The plica semilunaris: the sclera's medial end turns pinker toward the caruncle (drawn on
  // the tear film's mesh, below).
  float plica = smoothstep(kCaruncleStart - 0.4, kCaruncleStart, medial_iris_radii(local, left));
  col = mix(col, caruncle_colour(red) * 1.2, plica * 0.45);
  s.roughness = 0.1;
  s.f0 = 0.025;
  s.specular = uEyeCoat != 0 ? 0.2 : 1.2;
  return col;
}

vec3 material_id_colour(int m) {
  // Distinct flat colours for image-statistics tests (see RendererDesc::debugView).
  // Must match material_id_colour() in renderer/src/gl/camera.cpp; Hair is kHairIdColour.
  const vec3 ids[13] = vec3[13](vec3(1, 0, 0), vec3(0, 1, 0), vec3(0, 0, 1), vec3(1, 1, 0),
                                vec3(1, 0, 1), vec3(0, 1, 1), vec3(1, 0.5, 0), vec3(0.5, 0, 1),
                                vec3(0, 0.5, 0), vec3(0.5, 0.5, 0.5), vec3(1, 1, 1),
                                vec3(96.0 / 255.0, 48.0 / 255.0, 0.0), vec3(0, 0.5, 1));
  return ids[clamp(m, 0, 12)];
}


#if defined(VAGUS_MATERIAL)
// An imported avatar's materials. Every map has its own KHR_texture_transform
// (uUvTransform[k], uv' = T R S uv) and reads TEXCOORD_0, or TEXCOORD_1 where its texCoord
// says so (bit k of uTexCoordMask). The colour maps are sRGB textures (decoded by the
// sampler), the others linear.
in float vFaceWeight;
in vec2 vUv1;               // TEXCOORD_1 (TEXCOORD_0 where the character has no second set)
uniform int uTexCoordMask;  // bit k: map k reads TEXCOORD_1
uniform sampler2D uBaseColourMap, uNormalMap, uOcclusionMap, uEmissiveMap, uMetalRoughMap;
uniform int uMapMask;  // bit k: map k is present (kBaseMap ... kMetalRoughMap)
uniform mat3 uUvTransform[5];
uniform float uMetallic;
uniform vec3 uEmissive;      // linear
uniform int uAlphaMode;      // AlphaMode: 0 opaque, 1 mask, 2 blend
uniform float uAlphaCutoff;
uniform float uNormalScale, uOcclusionStrength;
uniform vec2 uIrisUv;        // Eyeball: the iris centre in UV (MeshUpload: the front-most vertex's)
uniform float uIrisUvRadius; // Eyeball: the iris radius in UV (measured on the texture)
uniform float uPupilRatio;   // the pupil's diameter over the iris's, from FaceState's pupil
const int kBaseMap = 0, kNormalMap = 1, kOcclusionMap = 2, kEmissiveMap = 3, kMetalRoughMap = 4;
// An eye texture's own pupil, as a fraction of its iris radius: painted at a middling pupil
// (4.9 mm of an 11.7 mm iris, effector pupil 0.5).
const float kTexturePupilRatio = 0.42;

bool has_map(int k) { return (uMapMask & (1 << k)) != 0; }
bool reads_uv1(int k) { return (uTexCoordMask & (1 << k)) != 0; }
// `uv` is TEXCOORD_0 as the caller has it (the eyeball's pupil stretches it).
vec2 map_uv(int k, vec2 uv) { return (uUvTransform[k] * vec3(reads_uv1(k) ? vUv1 : uv, 1.0)).xy; }

// The surface's directions of increasing u (t) and v (b) from screen derivatives, unit and
// tangent to n: no tangent attribute is needed (the glTF sample viewer's rule for meshes
// without tangents).
void uv_directions(vec3 n, vec2 uvSet, out vec3 t, out vec3 b) {
  vec3 dpdx = dFdx(vIn.worldPos), dpdy = dFdy(vIn.worldPos);
  vec2 dx = dFdx(uvSet), dy = dFdy(uvSet);
  float det = dx.x * dy.y - dy.x * dx.y;
  float inv = det < 0.0 ? -1.0 : 1.0;
  t = (dy.y * dpdx - dx.y * dpdy) * inv;
  b = (dx.x * dpdy - dy.x * dpdx) * inv;
  t -= n * dot(n, t);
  b -= n * dot(n, b);
  vec3 side = abs(n.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
  t = dot(t, t) > 1e-20 ? normalize(t) : normalize(cross(side, n));
  b = dot(b, b) > 1e-20 ? normalize(b) : normalize(cross(n, t));
}

#if defined(VAGUS_SKIN)
// A textured skin: the texture is the skin at rest; the haemoglobin and melanin model's
// change from its neutral tone (skinTone 0.5) multiplies it, and sweat, tears and tension
// wrinkles act on it as on the generated skin, all weighted by the face region. Returns the
// curvature for the skin LUT.
float textured_skin(inout Surface s) {
  float w = clamp(vFaceWeight, 0.0, 1.0);
  vec4 sweatTear = texture(uSweatTear, vIn.uv);
  float wet = clamp(max(sweatTear.r, sweatTear.g), 0.0, 1.0) * w;
  vec4 coarse = texture(uDetail, vIn.uv * 3.0);
  float stretch = clamp(vIn.tension.x, 0.0, 1.0);
  float compression = clamp(vIn.tension.y * uWrinkleStrength, 0.0, 1.0) * w;
  float crease = crease_height(vIn.uv, vIn.tension.zw, coarse.b, coarse.r, 20.0) *
                 (0.7 + 0.3 * coarse.r);
  float perfusion = clamp(vIn.skin.x * uPerfusionGain, 0.0, 1.0) * (1.0 - 0.4 * stretch);
  vec3 rest = skin_albedo_toned(perfusion, 0.5, 0.5);
  vec3 now = skin_albedo_toned(perfusion, 0.5, uSkinTone);
  s.albedo *= mix(vec3(1.0), now / max(rest, vec3(1e-4)), w);
  s.albedo *= 1.0 - 0.22 * compression * crease;
  float h = -crease * 0.0006 * compression + (sweatTear.g + sweatTear.r) * 0.0004 * w;
  vec3 mapped = s.n;
  s.n = bump(mapped, h);
  s.nDiffuse = normalize(mix(mapped, s.n, 0.35));
  s.cavity *= 1.0 - 0.25 * compression * coarse.b;
  s.roughness = mix(s.roughness, 0.12, wet);
  s.f0 = mix(0.028, 0.02, wet);
  s.specular = mix(0.8, 1.6, wet);
  return vIn.skin.y;
}
#endif

// Each kind has its own variant (llvmpipe runs both sides of a branch): VAGUS_MATERIAL_HAIR
// the hair cards, VAGUS_SKIN the textured skin, neither the rest (Generic, Eyeball).
vec4 material_shade(vec3 n) {
  vec2 uv = vIn.uv;
#if defined(VAGUS_SKIN) || defined(VAGUS_MATERIAL_HAIR)
  const bool eyeball = false;
#else
  bool eyeball = uMaterial == kEyeball;
#endif
  float irisR = max(uIrisUvRadius, 1e-4);
  vec2 fromIris = uv - uIrisUv;
  float ring = length(fromIris);
  if (eyeball && ring < irisR) {
    // The pupil: the texture's own (kTexturePupilRatio of the iris) drawn at the wanted size
    // by reading the iris stretched radially about its centre, [0, wanted] from [0, own] and
    // the rest of the iris from [own, iris].
    float own = kTexturePupilRatio * irisR;
    float want = clamp(uPupilRatio, 0.05, 0.95) * irisR;
    float from = ring < want ? ring * own / want
                             : own + (ring - want) * (irisR - own) / (irisR - want);
    uv = uIrisUv + fromIris * (from / max(ring, 1e-7));
  }
  vec4 base = uBaseColour;
  if (has_map(kBaseMap)) base *= texture(uBaseColourMap, map_uv(kBaseMap, uv));
#if defined(VAGUS_OPAQUE)
  // An opaque part: no discard anywhere, so the rasteriser tests and writes depth before
  // shading and hidden fragments cost nothing.
  float alpha = 1.0;
#else
  float alpha = base.a;
  if (uAlphaMode == 1) {
    if (alpha < uAlphaCutoff) discard;
    alpha = 1.0;
  } else if (uAlphaMode == 0) {
    alpha = 1.0;
  } else if (alpha < 0.004 || (uDebugView == 1 && alpha < 0.5)) {
    discard;  // nothing to blend; a blended part's id where it is mostly there
  }
#endif
  if (uDebugView == 1) return vec4(material_id_colour(uMaterial), 1.0);

  vec3 t, b;
  // The directions of the UV set the normal map is drawn in.
  uv_directions(gl_FrontFacing ? n : -n, reads_uv1(kNormalMap) ? vUv1 : vIn.uv, t, b);
  if (!gl_FrontFacing) {
    t = -t;
    b = -b;
  }
  if (has_map(kNormalMap)) {
    vec3 tn = texture(uNormalMap, map_uv(kNormalMap, uv)).xyz * 2.0 - 1.0;
    tn.xy *= uNormalScale;
    // b = n x t, the bitangent glTF's normal maps are drawn for (+Y up the image).
    n = normalize(mat3(t, cross(n, t), n) * tn);
  }
  if (uDebugView == 2) return vec4(n * 0.5 + 0.5, 1.0);

  float roughness = uRoughness, metallic = uMetallic;
  if (has_map(kMetalRoughMap)) {
    vec4 mr = texture(uMetalRoughMap, map_uv(kMetalRoughMap, uv));
    roughness *= mr.g;
    metallic *= mr.b;
  }
  roughness = clamp(roughness, 0.03, 1.0);
  metallic = clamp(metallic, 0.0, 1.0);
  float occlusion = 1.0;
  if (has_map(kOcclusionMap))
    occlusion = mix(1.0, texture(uOcclusionMap, map_uv(kOcclusionMap, uv)).r,
                    clamp(uOcclusionStrength, 0.0, 1.0));
  vec3 emissive = uEmissive;
  if (has_map(kEmissiveMap)) emissive *= texture(uEmissiveMap, map_uv(kEmissiveMap, uv)).rgb;

  Surface s;
  s.n = n;
  s.nDiffuse = n;
  s.roughness = roughness;
  s.f0 = mix(0.04, 1.0, metallic);
  s.specular = 1.0;
  s.cavity = occlusion;
  s.albedo = base.rgb * (1.0 - metallic);
  specularTint = mix(vec3(1.0), base.rgb, metallic);
  vec3 radiance;
#if defined(VAGUS_MATERIAL_HAIR)
  {
    // Hair cards: the strands run along the texture's v (as most exports lay them out).
    vec3 v = normalize(uCameraPos - vIn.worldPos);
    vec3 hue = base.rgb / max(base.r + base.g + base.b, 1e-3);
    vec3 dirs[3] = vec3[3](uKeyDir, uFillDir, uRimDir);
    vec3 cols[3] = vec3[3](uKeyColour, uFillColour, uRimColour);
    vec3 diffuse, specular;
    hair_light(b, n, v, hue, shadow_factor(), dirs, cols, diffuse, specular);
    radiance = (base.rgb * (diffuse + 0.7 * hemisphere(n)) + specular) * occlusion;
  }
#else
  {
    float curvature = 0.0;
#if defined(VAGUS_SKIN)
    curvature = textured_skin(s);
#endif
    if (eyeball) {
      // scleraRedness tints the sclera's texels (outside the iris) toward injected pink-red
      // at their own brightness, most away from the cornea.
      float red = smoothstep(0.3, 1.0, clamp(uScleraRedness, 0.0, 1.0));
      float sclera = smoothstep(irisR * 1.02, irisR * 1.3, ring);
      float spread = 0.7 + 0.3 * smoothstep(irisR * 1.3, irisR * 2.5, ring);
      float lum = dot(s.albedo, vec3(0.2126, 0.7152, 0.0722));
      s.albedo = mix(s.albedo, lum * vec3(1.0, 0.30, 0.26), red * 0.8 * sclera * spread);
      s.roughness = 0.1;
      s.f0 = 0.025;
      s.specular = 1.2;
    }
    radiance = shade(s, curvature, false, false);
  }
#endif
  radiance = (radiance + emissive) * uExposure;
  return vec4(encode_srgb(aces(radiance)) * alpha, alpha);
}
#endif

#if defined(VAGUS_HAIR)
// Short hair: the strand that reaches this layer, or discard. The roots sit in a tileable
// lattice of the rest pose (hair_maps.h, make_strand_field: one fetch gives the nearest
// root's distance and its random numbers). A layer at height h shows the strands rooted
// h * lean * length up the comb, which slants them down it. The light comes per vertex
// (hair.vert): the strands' own colour and the layer's depth are what vary per pixel.
vec4 hair_shade() {
  float h = hIn.height;
  vec3 q = (vIn.rest - hIn.combRest * (hIn.lean * h * hIn.len)) / hIn.cell;
  vec4 root = texture(uStrandField, q / uStrandFieldCells);
  float dist = root.r;                              // cells (kStrandFieldRange = 1)
  vec3 rnd = root.gba;
  // The hairline thins out; below an eighth of full density nothing grows (stray strands
  // there read as specks at a normal viewing size).
  float grows = step(rnd.y, hIn.coverage * 1.15) * step(0.125, hIn.coverage);
  float t = h / (0.55 + 0.45 * rnd.x);              // each strand its own length
  float radius = 0.45 * sqrt(max(1.0 - t, 0.0));   // tapering to the tip
  // The strand's edge, smoothed over a pixel: strands finer than a pixel blend instead of
  // aliasing into specks (the layers go inner to outer, so blending them is in order).
  float edge = clamp(fwidth(dist), 1e-3, 0.2);  // at grazing angles fwidth grows without bound
  float strand = grows * (1.0 - smoothstep(radius - edge, radius + edge, dist));
  if (h > 0.0 && strand < 0.02) discard;
  if (uDebugView == 1) {
    // Material ids (kHairIdColour): the roots' layer counts where it hides the skin.
    if (h == 0.0 && hIn.coverage * hIn.rootShade < 0.5) discard;
    return vec4(96.0 / 255.0, 48.0 / 255.0, 0.0, 1.0);
  }
  vec3 albedo = uHairColour * (h > 0.0 ? 0.7 + 0.6 * rnd.z : 0.8);
  // Deeper layers see less of the lights and the sky: the strands above shade them.
  float occlusion = mix(0.30, 1.0, h);
  vec3 radiance = (albedo * hIn.diffuse + hIn.specular) * occlusion * uExposure;
  float alpha = h > 0.0 ? strand : clamp(hIn.coverage * 1.2, 0.0, 1.0) * hIn.rootShade;
  return vec4(encode_srgb(aces(radiance)) * alpha, alpha);
}
#endif

void main() {
#if defined(VAGUS_SSS_COMPOSITE)
  {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec3 radiance = texelFetch(uSssDiffuse, px, 0).rgb + texelFetch(uSssSpecular, px, 0).rgb;
    fragColour = vec4(encode_srgb(aces(radiance)), 1.0);
    return;
  }
#endif
#if defined(VAGUS_DEFERRED)
  {
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 g0 = texelFetch(uGPosition, px, 0), g2 = texelFetch(uGSkin, px, 0);
    uvec4 g1 = texelFetch(uGSurface, px, 0);
    vec4 folds = unpackUnorm4x8(g1.z), bytes = unpackUnorm4x8(g1.w);
    vIn.worldPos = g0.xyz;
    vIn.uv = vec2(g0.w, uintBitsToFloat(g1.x));
    vIn.normal = oct_decode(unpackSnorm2x16(g1.y));
    vIn.tension = vec4(bytes.xy, bytes.z * 2.0 - 1.0, folds.w * 2.0 - 1.0);
    foldsIn = vec3(folds.xy * 2.0 - 1.0, folds.z);
    vIn.skin = vec4(bytes.w, g2.yzw);
    vIn.lip = g2.x;
    vIn.rest = vec3(0.0);
    vIn.shadowPos = uLightViewProj *
                    vec4(vIn.worldPos + normalize(vIn.normal) * uShadowNormalOffset, 1.0);
  }
  vec3 n = normalize(vIn.normal);
#else
  vec3 n = normalize(vIn.normal);
  if (!gl_FrontFacing) n = -n;
#endif
#if defined(VAGUS_HAIR)
  fragColour = hair_shade();
  return;
#endif
#if defined(VAGUS_MATERIAL)
  fragColour = material_shade(n);
  return;
#endif
#if defined(VAGUS_DEBUG)
  if (uDebugView == 1) {
    // The cornea is clear in this view too: the iris shows through the sclera shell.
    bool left;
    vec3 local = iris_local(left);
    bool cornea = uMaterial == kSclera &&
                  (uEyeCoat != 0 || (local.z > 0.0 && length(local.xy) < uIrisRadius * 1.02));
    int id = uMaterial == kIris && eyeball_is_sclera() ? kSclera : uMaterial;
    fragColour = cornea ? vec4(0.0) : vec4(material_id_colour(id), 1.0);
    return;
  }
  if (uDebugView == 2) {
    fragColour = vec4(n * 0.5 + 0.5, 1.0);
    return;
  }
#endif
#if defined(VAGUS_SKIN) || defined(VAGUS_EYE) || defined(VAGUS_MOUTH)

  vec4 sweatTear = texture(uSweatTear, vIn.uv);
  float wet = clamp(max(sweatTear.r, sweatTear.g), 0.0, 1.0);
  Surface s;
  s.n = n;
  s.nDiffuse = n;
  s.roughness = uRoughness;
  s.f0 = 0.04;
  s.specular = 1.0;
  s.cavity = 1.0;
  s.albedo = uBaseColour.rgb;
  float alpha = 1.0;
  float curvature = 0.0;
  bool teeth = false, interior = false;

  if (false) {
#if defined(VAGUS_SKIN)
  } else if (IS_PART(kSkin)) {
    vec4 coarse = texture(uDetail, vIn.uv * 3.0);
    vec4 fine = texture(uDetail, vIn.uv * uDetailScale);
    float stretch = clamp(vIn.tension.x, 0.0, 1.0);
    float compression = clamp(vIn.tension.y * uWrinkleStrength, 0.0, 1.0);
    float lip = clamp(vIn.lip, 0.0, 1.0);
    // The crease lines wobble and fade with the low-frequency albedo noise (not the pores:
    // pore-scale wobble breaks the lines into dots).
    float crease = crease_height(vIn.uv, vIn.tension.zw, coarse.b, coarse.r, 20.0) *
                   (0.7 + 0.3 * coarse.r);
    // Fine lines at rest, where the face habitually folds (habitual_folds.h): finer and
    // shallower than an expression's creases, broken up by the albedo noise so that they
    // come and go along their length rather than rule a grating.
    float patches = texture(uDetail, vIn.uv * 7.0 + vec2(0.37, 0.61)).r;
    float foldDepth = foldsIn.z * uFineLines * smoothstep(0.3, 0.7, patches);
    float fineLine = foldDepth > 0.0
                         ? crease_height(vIn.uv, foldsIn.xy, 0.0, coarse.r + patches, 55.0)
                         : 0.0;
    // Stretched skin blanches (blood pushed out of the capillaries); perfusion follows.
    float perfusion = clamp(vIn.skin.x * uPerfusionGain, 0.0, 1.0) * (1.0 - 0.4 * stretch);
    curvature = vIn.skin.y;
    s.cavity = vIn.skin.z;
    s.albedo = skin_albedo(perfusion, coarse.r);
    // Height field: pores (softened where stretched), wrinkles where compressed, droplets.
    float pores = (fine.g - 0.5) * 0.00012 * uPoreStrength * (1.0 - 0.5 * stretch);
    float wrinkles = -crease * 0.0006 * compression;
    float droplets = (sweatTear.g + sweatTear.r) * 0.0004;
    float lines = -fineLine * 0.00013 * foldDepth;
    float h = pores * (1.0 + 2.0 * wet) + wrinkles + lines + droplets;
    s.n = bump(n, h);
    s.nDiffuse = normalize(mix(n, s.n, 0.35));
    s.albedo *= (1.0 - 0.22 * compression * crease) * (1.0 - 0.05 * foldDepth * fineLine);
    // The vermilion: thin epithelium over dense capillaries, so the lips are as red as the
    // blood under them (darker with melanin, bluish-grey when pale, deeper when flushed).
    if (lip > 0.0) {
      float t = clamp(uSkinTone, 0.0, 1.0) - 0.5;
      vec3 vermilion = mix(vec3(0.50, 0.13, 0.12), vec3(0.16, 0.045, 0.04), uMelanin);
      vermilion *= mix(vec3(1.0), vec3(1.08, 0.80, 0.82), max(t, 0.0) * 2.0);
      float vl = dot(vermilion, vec3(0.2126, 0.7152, 0.0722));
      vermilion = mix(vermilion, vl * vec3(0.95, 0.92, 1.05) * 1.15, max(-t, 0.0) * 1.2);
      s.albedo = mix(s.albedo, vermilion * (0.92 + 0.16 * coarse.r), lip * 0.9);
    }
    // Eyebrows painted into the albedo: hair colour follows melanin, strands from the tile.
    float brow = vIn.skin.w * (0.35 + 0.65 * texture(uDetail, vIn.uv * vec2(23.0, 61.0)).b);
    vec3 hair = mix(vec3(0.045, 0.026, 0.014), vec3(0.012, 0.008, 0.005), uMelanin);
    float browCover = smoothstep(0.08, 0.45, brow) * 0.85;
    s.albedo = mix(s.albedo, hair, browCover);
    s.cavity *= 1.0 - 0.25 * compression * coarse.b;
    // Sweat and tears: a water film, smoother and more specular.
    // The lips are moist and smoother than skin.
    s.roughness = mix(mix(mix(0.46, 0.7, browCover), 0.32, lip), 0.12, wet);
    s.f0 = mix(0.028, 0.02, wet);
    s.specular = mix(mix(0.8, 1.1, lip), 1.6, wet);
#endif
#if defined(VAGUS_EYE)
  } else if (IS_PART(kIris) && eyeball_is_sclera()) {
    s.albedo = sclera_colour(s);
  } else if (IS_PART(kIris)) {
    // Iris: radial fibres, a dark limbal ring, the pupil a disc of radius uPupilRadius, all
    // seen through the cornea: the view ray refracts at its surface and meets the iris a
    // chamber's depth further in, so the pattern shifts toward the viewer as the eye turns
    // away and is magnified a little head-on (Jimenez et al. 2012).
    bool left;
    vec3 local = iris_local(left);
    vec3 px = dFdx(vIn.worldPos), py = dFdy(vIn.worldPos);
    vec3 rx = dFdx(vIn.rest), ry = dFdy(vIn.rest);
    vec3 view = carry(normalize(uCameraPos - vIn.worldPos), px, py, rx, ry);
    float rc = uEyeRadius * kCorneaRadii;
    vec3 nc = normalize(vec3(local.xy, sqrt(max(rc * rc - dot(local.xy, local.xy), 0.0))));
    vec3 t = refract(-normalize(view), nc, 1.0 / 1.376);
    // Where the ray meets the iris plane: through a hole in the mesh for the pupil, the
    // ball's back would otherwise carry the pattern, shrunk by its distance.
    vec3 vr = normalize(view);
    if (uIrisPlane > 0.0) local.xy += vr.xy * ((uIrisPlane - local.z) / max(vr.z, 0.3));
    float u0 = length(local.xy) / max(uIrisRadius, 1e-5);
    // The anterior chamber is deepest at the pupil and closes at the iris root.
    float depth = kChamberRadii * uEyeRadius * max(1.0 - u0 * u0, 0.0);
    vec2 xy = local.xy + t.xy * (depth / max(-t.z, 0.3));
    float ring = length(xy);
    vec2 q = xy / max(uIrisRadius, 1e-5);
    vec4 fine = texture(uDetail, q * 0.35 + (left ? 0.25 : 0.75));
    float angle = atan(q.y, q.x);
    float fibre = 0.5 + 0.5 * sin(angle * 61.0 + fine.r * 6.0) * sin(angle * 23.0 + fine.b * 3.0);
    float u = clamp(ring / max(uIrisRadius, 1e-5), 0.0, 1.0);
    vec3 iris = mix(vec3(0.055, 0.026, 0.011), vec3(0.16, 0.085, 0.035), fibre * 0.7 + 0.3 * fine.r);
    iris = mix(iris, vec3(0.20, 0.13, 0.05), smoothstep(0.45, 0.25, u) * 0.5);  // collarette
    // The limbal ring: a dark band at the iris's edge, where the sclera begins to overlap it.
    iris = mix(iris, vec3(0.018, 0.014, 0.012), smoothstep(0.78, 0.97, u) * kLimbalRing);
    float inPupil = 1.0 - smoothstep(uPupilRadius * 0.94, uPupilRadius * 1.04, ring);
    s.albedo = mix(iris, vec3(0.003), inPupil);
    // The highlight is the cornea's, a wet and sharp one, on its normal: the iris's own
    // surface is hidden under the tear film.
    // It lies where the view ray leaves the cornea, about a chamber's depth out along it.
    vec2 xyc = local.xy + vr.xy * (kChamberRadii * uEyeRadius / max(vr.z, 0.3));
    vec3 ncOut = normalize(vec3(xyc, sqrt(max(rc * rc - dot(xyc, xyc), 0.0))));
    s.n = normalize(carry(ncOut, rx, ry, px, py));
    // The studio's surroundings are dim: a faint sky in the cornea, so the pupil stays black.
    s.roughness = specular_aa(s.n, 0.03);
    s.f0 = 0.025;
    s.specular = 0.4;
    catchLight = 1.0;
  } else if (IS_PART(kSclera) && uEyeCoat != 0) {
    // The clear, wet outer shell of the eyeball (cornea and the tear film over the sclera):
    // reflection only, added over what lies beneath.
    s.albedo = vec3(0.0);
    s.roughness = 0.04;
    s.f0 = 0.03;
    s.specular = 1.0;
    alpha = 0.0;
  } else if (IS_PART(kSclera)) {
    bool left;
    vec3 local = iris_local(left);
    if (local.z > 0.0 && length(local.xy) < uIrisRadius * 1.02) {
      alpha = 0.0;  // the clear cornea over a separate iris mesh
      s.albedo = vec3(0.0);
    } else {
      s.albedo = sclera_colour(s);
    }
  } else if (IS_PART(kLacrimalFluid)) {
    // The tear meniscus along the lids: a thin wet film that catches the lights even on a dry
    // eye, a reflective band as tearLine rises. At the inner canthus it lies over the
    // caruncle, moist pink tissue.
    bool left;
    float medial = medial_iris_radii(iris_local(left), left);
    float caruncle = smoothstep(kCaruncleStart, kCaruncleStart + 0.3, medial);
    s.albedo = caruncle_colour(smoothstep(0.3, 1.0, clamp(uScleraRedness, 0.0, 1.0))) * caruncle;
    s.roughness = mix(0.05, 0.15, caruncle);
    s.f0 = 0.02 + 0.2 * uTearLine;
    s.specular = 1.0 + 1.8 * uTearLine;
    alpha = mix(0.12 + 0.53 * clamp(uTearLine, 0.0, 1.0), 0.85, caruncle);
  } else if (IS_PART(kEyeOcclusion)) {
    // A soft shadow where the lids meet the eyeball: darker toward the corners and lids.
    bool left;
    vec3 local = eye_local(left);
    float radial = length(local.xy) / max(uIrisRadius * 2.1, 1e-5);
    s.albedo = vec3(0.0);
    s.specular = 0.0;
    // The inner corner stays light: the caruncle's moist pink, not a shadow, fills it.
    alpha = 0.55 * smoothstep(0.55, 1.0, radial) *
            (1.0 - 0.75 * smoothstep(kCaruncleStart - 0.6, kCaruncleStart, medial_iris_radii(local, left)));
  } else if (IS_PART(kEyeBlend)) {
    s.albedo = skin_albedo(0.2, 0.5) * 0.8;
    s.specular = 0.0;
    alpha = 0.25;
  } else if (IS_PART(kEyelashes)) {
    // Lash cards carry no texture, and their UVs are an atlas of many small cards, so strands
    // come from the geometry: lashes fan out from the lid margin, so a strand is a sector of
    // the angle about the eye centre, and its length runs with the distance from that centre
    // past the margin. Lower lashes are short, sparse and fine (FACS photographs show them as
    // a faint line); strands thinner than a pixel fade to their mean cover instead of
    // aliasing into a hatched band.
    bool left;
    vec3 local = eye_local(left);
    float reach = length(local) / max(uEyeRadius, 1e-4) - kLashRootRadii;
    bool lower = local.y < -0.15 * uEyeRadius;
    float perRadian = lower ? 22.0 : 42.0;
    float x = atan(local.y, left ? local.x : -local.x) * perRadian;
    float strandId = floor(x);
    float jitter = fract(sin(strandId * 12.9898 + (left ? 3.1 : 7.7)) * 43758.5453);
    float len = (lower ? 0.11 : 0.55) * (0.65 + 0.35 * jitter);
    float along = clamp(reach / len, 0.0, 1.0);
    float thickness = mix(lower ? 0.28 : 0.42, 0.08, along);
    float d = abs(fract(x + 0.3 * jitter) - 0.5) * 2.0;
    float aa = max(fwidth(x) * 2.0, 1e-3);
    float strand = 1.0 - smoothstep(thickness - aa, thickness + aa, d);
    strand = mix(strand, thickness, smoothstep(0.25, 0.8, fwidth(x)));
    float body = smoothstep(1.0, 0.6, along) * smoothstep(-0.04, 0.0, reach);
    s.albedo = vec3(0.012, 0.009, 0.007);
    s.roughness = 0.5;
    alpha = (lower ? 0.55 : 0.9) * strand * body;
#endif
#if defined(VAGUS_MOUTH)
  } else if (IS_PART(kTeeth) || IS_PART(kGumsTongue) || IS_PART(kMouthSocket)) {
    // Inside the mouth, light falls off with depth.
    float depth = clamp((vIn.rest.z - uMouthDepth.x) / max(uMouthDepth.y - uMouthDepth.x, 1e-4),
                        0.0, 1.0);
    s.cavity = mix(0.15, 1.0, depth * depth);
    interior = true;
    if (IS_PART(kTeeth)) {
      // Enamel: translucent, so its diffuse is wrapped (half-Lambert) rather than cut at the
      // terminator, and its specular broad and faint: the small, dense tooth mesh under a
      // sharp highlight and a hard shadow read as grey noise. Ivory: white enamel over
      // yellowish dentin (albedo about 0.7).
      s.albedo = vec3(0.72, 0.67, 0.56);
      // Light diffuses through the enamel: the diffuse normal leans toward the viewer,
      // which evens out the facets of each tooth.
      s.nDiffuse = normalize(n + 2.0 * normalize(uCameraPos - vIn.worldPos));
      s.roughness = 0.5;
      s.specular = 0.15;
      teeth = true;
    } else if (IS_PART(kGumsTongue)) {
      s.albedo = vec3(0.55, 0.17, 0.16);
      s.roughness = 0.3;
    } else {
      s.albedo = vec3(0.20, 0.04, 0.04);
      s.roughness = 0.5;
    }
  } else {
    alpha = uBaseColour.a;
#endif
  }

  vec3 radiance = shade(s, curvature, teeth, interior);
#if defined(VAGUS_EYE)
  // The key and the fill are softboxes: on a wet surface each one's reflection is a small
  // bright patch of the key's angular size (uKeySpread), the
  // catch-lights, not GGX's points.
  {
    vec3 r = reflect(-normalize(uCameraPos - vIn.worldPos), s.n);
    float k = max(uKeySpread, 0.05), k2 = k * k;
    float key = smoothstep(1.0 - 2.0 * k2, 1.0 - 0.5 * k2, dot(r, uKeyDir));
    float fill = smoothstep(1.0 - 2.0 * k2, 1.0 - 0.5 * k2, dot(r, uFillDir));
    radiance += catchLight * kCatchLight *
                (key * keyVisibility * uKeyColour + fill * 0.35 * uFillColour);
  }
#endif
  radiance *= uExposure;
#if defined(VAGUS_SSS)
  // A pixel on a silhouette can shade to NaN (its screen-space differences span two
  // surfaces); tone mapping hides one pixel of it, the blur would spread it: it counts as
  // off the skin (alpha 0) and as black.
  vec3 diffuseOut = shadedDiffuse * uExposure, specularOut = shadedSpecular * uExposure;
  bool usable = !any(isnan(diffuseOut)) && !any(isinf(diffuseOut));
  fragColour = usable ? vec4(diffuseOut, 1.0) : vec4(0.0);
  fragSpecular = any(isnan(specularOut)) || any(isinf(specularOut)) ? vec4(0.0)
                                                                     : vec4(specularOut, 1.0);
  return;
#endif
  vec3 encoded = encode_srgb(aces(radiance));
  // Blending is premultiplied (ONE, ONE_MINUS_SRC_ALPHA); the tear film's reflection adds.
  fragColour = vec4(IS_PART(kLacrimalFluid) ? encoded : encoded * alpha, alpha);
#endif
}
