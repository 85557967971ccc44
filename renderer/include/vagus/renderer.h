// Renderer: draws a FaceState of a Character and hands the pixels back.
//
//   auto made = vagus::create_renderer({.width = 1280, .height = 720}, character);
//   if (!made.renderer) { log(made.error); return; }
//   vagus::Image frame = made.renderer->draw(face_state);   // RGBA, top row first
//   vagus::write_png("still.png", frame);                   // vagus/image_io.h
//
// Backends (RendererDesc::backend):
//  - Offscreen: EGL (an enumerated EGL device, else the surfaceless platform; no display
//    server), OpenGL 4.5 core, framebuffer objects (multisampled when asked, then resolved).
//    The default.
//  - Window: a GLFW window (X11) with the same GL draw path; draw() also presents.
//  - Null: no GL at all. Runs the rig and returns frames of the requested size whose
//    content is documented (see null_frame_content() below): code above the renderer can
//    be tested anywhere.
// Every desc field's zero value is a sensible default (sokol style). Errors a user can
// cause (no EGL, no shader dir, bad size) come back as CreateResult::error, never an abort.
// A Renderer is bound to the thread that created it (GL contexts are thread-bound).
//
// Link: vagus_renderer (brings EGL, OpenGL (glvnd), GLFW, libpng, turbojpeg).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "vagus/character.h"
#include "vagus/face_state.h"
#include "vagus/image.h"  // Image, kMaxFrameWidth/Height (vagus_core)

namespace vagus {

inline constexpr int kDefaultFrameWidth = 640;
inline constexpr int kDefaultFrameHeight = 480;

enum class Backend : std::uint8_t {
  Default,    // Offscreen
  Offscreen,  // EGL surfaceless
  Window,     // GLFW (X11)
  Null,       // no GL; rig only
};

enum class DevicePreference : std::uint8_t {
  Default,   // the VAGUS_SOFTWARE_GL / LIBGL_ALWAYS_SOFTWARE environment decides, else GPU
  Software,  // Mesa llvmpipe (EGL_MESA_device_software / LIBGL_ALWAYS_SOFTWARE)
  Hardware,  // the first non-software EGL device; falls back to software when none
};

// Camera presets for "views" of the face, and Body: the whole figure from the front.
enum class CameraView : std::uint8_t { Front, ThreeQuarter, Profile, Body };
inline constexpr std::array<const char*, 4> kCameraViewNames = {"front", "three-quarter",
                                                                "profile", "body"};

struct Camera {
  glm::vec3 eye{0.0f, 0.0f, 0.6f};     // character space, metres
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  glm::vec3 up{0.0f, 1.0f, 0.0f};
  float fovY = 0.0f;                   // radians; 0: 25 degrees (a portrait lens)
  float nearPlane = 0.0f, farPlane = 0.0f;  // 0: 0.05 m and 5 m
};

// A camera framing the character's head for a view (Body: the whole figure). aspect = width /
// height. The head is framed from Character::anatomy: the fitted eyes, else the head box, else
// the face box, else the top of the figure.
Camera camera_preset(CameraView view, const Character& character, float aspect);

// The projection * view matrix every backend uses (OpenGL clip space, y up).
glm::mat4 view_projection(const Camera& camera, float aspect);
// Where a character-space point lands in a frame: x right, y down from the top-left corner,
// in pixels. false when the point is behind the camera.
bool project_to_pixel(const Camera& camera, int width, int height, const glm::vec3& point,
                      glm::vec2& pixel);

// Named starting points for a LightRig: its zero fields take the preset's values, then the
// defaults below.
enum class LightPreset : std::uint8_t {
  Studio,  // the defaults: a soft key from the upper left, a cool fill, a rim (three-point)
  Even,    // a broad frontal key, strong fill, little shadow: for stimuli that want the face
           // evenly lit (the shading carries less of the expression's shape, and no side)
};
struct LightRig;
// "studio", "even"; parse_light_preset is false for anything else.
const char* light_preset_name(LightPreset preset);
bool parse_light_preset(const std::string& name, LightPreset& preset);
// The rig with its zero fields filled from its preset (Studio: unchanged).
LightRig apply_light_preset(LightRig light);

// Three-point light plus an environment term. Intensities are linear radiance scales.
struct LightRig {
  LightPreset preset = LightPreset::Studio;
  glm::vec3 keyDirection{0.0f};   // toward the light; 0: upper left front (-0.45, 0.55, 0.70)
  glm::vec3 keyColour{0.0f};      // 0: warm white (1.00, 0.96, 0.90)
  float keyIntensity = 0.0f;      // 0: 2.4
  glm::vec3 fillDirection{0.0f};  // 0: right, low (0.65, 0.05, 0.75)
  float fillIntensity = 0.0f;     // 0: 0.7 (cool)
  glm::vec3 rimDirection{0.0f};   // 0: behind above (0.2, 0.6, -0.8)
  float rimIntensity = 0.0f;      // 0: 1.4
  // Softness of the key light's shadow edge: the standard deviation (metres) of the blur of
  // the variance shadow map, so the penumbra is about 4x this wide near the occluder. 0: 3.5 mm;
  // negative: no blur (a hard edge, with keySpread negative too).
  float keyShadowSoftness = 0.0f;
  // Angular size of the key light (radians, the standard deviation of its direction: a
  // softbox): a shadow's penumbra widens by this much per metre between the occluder and the
  // receiver, so the jaw's shadow on the neck is broad and the nose's stays crisp.
  // 0: 0.14 (a softbox about 1 m wide at 2 m); negative: a point light.
  float keySpread = 0.0f;
  float environment = 0.0f;       // 0: 0.35 (hemispheric sky/ground ambient)
  float exposure = 0.0f;          // 0: 1.0; scales radiance before ACES tone mapping
  bool useSceneLuminance = false; // scale exposure by FaceState::luminance / 100 cd/m2
};

// Skin appearance of the identity (not the moment: moments come through FaceState).
struct SkinDesc {
  // Melanin 0 (very light) .. 1 (very dark). Zero default is not "none": see below.
  float melanin = 0.3f;
  float perfusionGain = 1.0f;   // scales the blood perfusion map (cheeks, nose, lips, ears)
  float poreStrength = 1.0f;    // fine normal detail (pores) strength, 0 off
  float wrinkleStrength = 1.0f; // shading of compression from the tension attribute, 0 off
  // Fine lines at rest where the character's own expressions fold its skin (forehead,
  // glabella, crow's feet, under the eyes, nasolabial, lips, chin, neck: habitual_folds.h),
  // 0 off; 1 an adult's, larger deeper.
  float fineLines = 1.0f;
  std::uint32_t mapSeed = 0;    // seed of the generated skin maps (albedo, pores); 0: 1
};

// Scalp hair, grown over the skin as shells (HairPass): the heads carry none. Where it grows
// and which way it lies come from the rest mesh (a fitted skull and a hairline).
enum class HairStyle : std::uint8_t {
  None,   // the bald head (stimulus sets that want no hair)
  Short,  // a short crop, about a centimetre
};
inline constexpr int kDefaultHairShells = 16;
inline constexpr int kMaxHairShells = 64;
struct HairDesc {
  HairStyle style = HairStyle::Short;
  glm::vec3 colour{0.0f};   // linear; 0: dark brown (0.030, 0.019, 0.012)
  float length = 0.0f;      // metres at the crown (the back and sides are shorter); 0: 0.014
  int shells = 0;           // layers, 2..kMaxHairShells; 0: kDefaultHairShells
  // A character with hair of its own (a MaterialKind::Hair part) draws no shells (nor their
  // brows) unless this is set.
  bool overOwnHair = false;
};
// "none", "short"; parse_hair_style is false for anything else.
const char* hair_style_name(HairStyle style);
bool parse_hair_style(const std::string& name, HairStyle& style);

// What draw() shows. MaterialId paints each MaterialKind in one flat colour (material_id_colour)
// without lighting or blending, so tests can count pixels of a part (iris, sclera, skin).
enum class DebugView : std::uint8_t { Shaded, MaterialId, Normals };

// How the skin is shaded (every other part is shaded as it is drawn).
enum class SkinShading : std::uint8_t {
  Default,   // Deferred when single-sampled, Forward with MSAA
  // Shaded as its triangles are drawn: screen-space derivatives exact at every edge.
  Forward,
  // Its attributes into a G-buffer, then one full-screen shading pass: each covered pixel
  // is shaded once. Faster on llvmpipe, which shades a dense mesh's small triangles in
  // blocks of pixels and pays the whole skin shader for every lane of a block. Pixels on a
  // silhouette or UV seam lose their pore/wrinkle normal. Single-sampled only.
  Deferred,
};

// How much a frame may cost (RendererDesc::quality).
//  - Live: what vagusd streams at 30 fps on llvmpipe: the frame at its size, the pre-integrated
//    skin LUT for the light that bleeds past the terminator.
//  - Still: what vagus-render writes: drawn at kStillSupersample times the size and averaged
//    down, single-sampled (so the skin is deferred on a GPU too) with screen-space separable
//    subsurface scattering of the skin's diffuse light (Jimenez et al. 2015: two 1-D passes of
//    kSssSamples over a sum-of-Gaussians skin profile), and each shadow's penumbra blurred at
//    its own mip level per pixel (the live tier blends two fixed levels). An imported avatar's
//    textured skin is shaded forward and gets no scattering.
enum class Quality : std::uint8_t { Live, Still };
inline constexpr std::array<const char*, 2> kQualityNames = {"live", "still"};
// "live", "still"; parse_quality is false for anything else.
const char* quality_name(Quality quality);
bool parse_quality(const std::string& name, Quality& quality);
// The still tier's supersampling per axis; the frame drawn is at most kMaxFrameWidth x
// kMaxFrameHeight, so a larger still is drawn at a lower factor (1 at the largest sizes).
inline constexpr int kStillSupersample = 2;
// Samples of each 1-D scattering pass (odd: the centre and pairs either side).
inline constexpr int kSssSamples = 17;

// The flat sRGB colour of a MaterialKind in DebugView::MaterialId (0, 128 or 255 per channel;
// Hair: kHairIdColour); distinct for every kind.
std::array<std::uint8_t, 3> material_id_colour(MaterialKind kind);
// The hair (HairPass's scalp and brows, and an avatar's MaterialKind::Hair parts) in
// DebugView::MaterialId, so that a mask of the skin leaves out the skin the hair covers.
inline constexpr std::array<std::uint8_t, 3> kHairIdColour{96, 48, 0};

struct RendererDesc {
  Backend backend = Backend::Default;
  DevicePreference device = DevicePreference::Default;
  int width = 0, height = 0;    // 0: kDefaultFrameWidth x kDefaultFrameHeight
  Quality quality = Quality::Live;
  int samples = 0;              // MSAA samples; 0: 1 on llvmpipe (MSAA is 5-7x slower), 4 on a GPU
                                // (Quality::Still: always 1, it supersamples instead)
  bool fxaa = false;            // a post FXAA pass (about +70 % frame time on llvmpipe)
  int shadowMapSize = 0;        // 0: 256; key-light shadow map edge in texels (64..8192)
  // The shadow map is kept while the light is still and no vertex moved more than this
  // many shadow-map texels since it was drawn; 0: 0.5. Negative: redraw on any change.
  float shadowReuseTexels = 0.0f;
  // Waits for the GPU (glFinish) after each stage so FrameTimings splits the frame by stage;
  // costs some speed, for benchmarks and diagnosis only.
  bool profile = false;
  // Quality::Live draws the mouth interior, the shadow casters and the hair shells with
  // coarse triangles over the same vertices (about a quarter of them, within 0.2-0.5 mm of
  // the surface): on llvmpipe their vertex work runs on one thread. The still tier always
  // draws them whole; false: whole in both.
  bool coarseGeometry = true;
  // On llvmpipe, keeps each rasteriser thread on a CPU of its own (gl/raster_threads.h): left
  // to the scheduler, the first frame after a still spell ran a third slower.
  bool pinRasteriserThreads = true;
  SkinShading skinShading = SkinShading::Default;
  CameraView view = CameraView::Front;
  LightRig light;
  SkinDesc skin;
  HairDesc hair;
  std::string shaderDir;        // empty: $VAGUS_SHADER_DIR, then the build's shaders/
  bool warmUp = true;           // one hidden draw of every pipeline at create (llvmpipe JIT)
  DebugView debugView = DebugView::Shaded;
  // Window backend only.
  std::string windowTitle;      // empty: "Vagus"
  bool windowVisible = true;    // false: a hidden window (tests)
  bool vsync = false;
};

struct RendererInfo {
  std::string backend;   // "egl-offscreen", "glfw-window", "null"
  std::string device;    // GL_RENDERER (e.g. "llvmpipe (LLVM 15.0.6, 256 bits)") or "none"
  std::string version;   // GL_VERSION or "none"
  int samples = 1;       // the MSAA sample count in effect
  bool software = false; // a CPU rasteriser
  bool deferredSkin = false;  // the skin is shaded in a deferred pass (SkinShading)
  Quality quality = Quality::Live;
  int supersample = 1;        // drawn at this many times the frame's size per axis
  bool subsurface = false;    // the skin's diffuse light is scattered (Quality::Still, deferred)
  double startupSeconds = 0.0;  // create(), including warm-up
  int pinnedThreads = 0;        // llvmpipe rasteriser threads pinned (pinRasteriserThreads)
};

// Where the last draw() spent its time, milliseconds of wall-clock time. Without
// RendererDesc::profile the GPU stages overlap and only rig, upload and total are exact.
struct FrameTimings {
  double rig = 0.0;       // CPU rig (skipped when the pose did not change)
  double upload = 0.0;    // vertex buffers, TensionMap, crease field, sweat/tear texture
  double shadow = 0.0;    // key-light shadow map (0 when reused)
  double face = 0.0;      // opaque and blended parts: the sum of the four below
  double faceSkin = 0.0;     // the deferred skin's G-buffer and its shading (0 when forward)
  double faceParts = 0.0;    // the opaque parts: eyes, mouth, forward skin
  double faceHair = 0.0;     // the hair shells
  double faceBlended = 0.0;  // the blended parts, back to front
  double post = 0.0;      // resolve and FXAA
  double readback = 0.0;  // glReadPixels into the Image
  double total = 0.0;
  bool rigSkipped = false, shadowReused = false;
  bool mouthHidden = false;  // the mouth interior was skipped (its box hidden behind the lips)
  // Drawn only within the eyes' rectangle, over the frame before (Quality::Live: nothing but
  // the eyes, their lids and their effectors had changed; a blink, a saccade, drift).
  bool partial = false;
};

class Renderer {
 public:
  virtual ~Renderer() = default;

  // Renders the state and reads the frame back. Never throws for a bad state: values out
  // of range are clamped, a state for another character draws this one.
  virtual Image draw(const FaceState& state) = 0;

  // Resizes the framebuffer. false (and nothing changes) outside 1..kMax sizes.
  virtual bool resize(int width, int height) = 0;

  virtual void set_camera(const Camera& camera) = 0;
  virtual void set_view(CameraView view) = 0;  // camera_preset for the current aspect
  virtual Camera camera() const = 0;
  virtual void set_light(const LightRig& light) = 0;
  virtual void set_skin(const SkinDesc& skin) = 0;
  virtual void set_hair(const HairDesc& hair) = 0;
  virtual void set_debug_view(DebugView view) = 0;

  virtual RendererInfo info() const = 0;
  virtual const Character& character() const = 0;
  virtual int width() const = 0;
  virtual int height() const = 0;

  // Window backend: processes window events; true once the user asked to close it.
  // Other backends: always false.
  virtual bool poll_close() { return false; }

  // Stage times of the last draw() (all zero before the first and on the Null backend).
  virtual FrameTimings last_timings() const { return {}; }
};

struct CreateResult {
  std::unique_ptr<Renderer> renderer;  // null on failure
  std::string error;                   // why, when renderer is null
};

CreateResult create_renderer(const RendererDesc& desc, std::shared_ptr<const Character> character);

// What the Null backend draws: a vertical gradient whose colour follows the state so tests
// above the renderer can see it change. Pixel (x, y), y = 0 top:
//   R = 255 * skinTone, G = 255 * pupil, B = 255 * (y / (height - 1)), A = 255.
void null_frame_content(const FaceState& state, Image& frame);

// Parses "front" | "three-quarter" | "profile" | "body"; false for anything else.
bool parse_camera_view(const std::string& text, CameraView& view);

}  // namespace vagus
