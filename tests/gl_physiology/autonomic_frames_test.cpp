// The autonomic signs as they reach the rendered frame: skin tone from the synergy model and
// from a running Physiology, sweat on the forehead, tears below the inner eye corner, and the
// four conditions of the paper's Figure 6 (examples/figure6/) played through the Realizer.
// Everything is measured with image statistics over regions found through the MaterialId
// view and boxes placed in character space; no byte goldens.
#include "vagus_paths.h"  // generated: where the tree lies
#include <array>
#include <fstream>
#include <set>
#include <sstream>
#include <variant>

#include "frame_stats.h"
#include "vagus/physiology.h"
#include "vagus/realizer.h"

namespace vagus {
namespace {

using frames::Box;
using frames::Mask;

constexpr int kW = 320, kH = 240;
constexpr double kTick = 1.0 / 30.0;  // the frame rate of vagus-render

class AutonomicFrames : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    character_ = frames::shared_character();
    RendererDesc desc;
    desc.width = kW;
    desc.height = kH;
    auto made = create_renderer(desc, character_);
    ASSERT_NE(made.renderer, nullptr) << made.error;
    renderer_ = std::move(made.renderer);
  }
  static void TearDownTestSuite() { renderer_.reset(); }

  void SetUp() override {
    ASSERT_NE(renderer_, nullptr);
    renderer_->set_view(CameraView::Front);
    renderer_->set_debug_view(DebugView::Shaded);
    renderer_->set_skin(SkinDesc{});
    const Character& c = *character_;
    mid_ = 0.5f * (c.leftEye.centre + c.rightEye.centre);
    iod_ = glm::length(c.leftEye.centre - c.rightEye.centre);
  }

  Image draw(const FaceState& s, DebugView view = DebugView::Shaded) {
    renderer_->set_debug_view(view);
    Image f = renderer_->draw(s);
    renderer_->set_debug_view(DebugView::Shaded);
    return f;
  }

  // The front view's direction, aimed at `target` and `zoom` times closer.
  void close_up(const glm::vec3& target, float zoom) {
    Camera cam = camera_preset(CameraView::Front, *character_, float(kW) / kH);
    const glm::vec3 offset = (cam.eye - cam.target) / zoom;
    cam.target = target;
    cam.eye = target + offset;
    cam.nearPlane = 0.01f;
    renderer_->set_camera(cam);
  }

  FaceState neutral() const {
    FaceState s;
    s.character = character_->name;
    return s;
  }

  // A Physiology run at the renderer's frame rate from 0 to `seconds` with fixed targets,
  // on an upright head with open lids (no blinks: tears well up at the caruncle).
  FaceState physiology(const ChannelTargets& targets, double seconds, std::uint64_t seed = 7) {
    PhysiologyOptions options;
    options.seed = seed;
    Physiology body(options);
    FaceState s = neutral();
    const auto ticks = static_cast<int>(std::lround(seconds / kTick));
    for (int k = 0; k <= ticks; ++k) body.step(k * kTick, targets, s);
    // A unique revision per drawn texture: the renderer re-uploads on a change of revision,
    // and two separate runs may reach the same count.
    s.sweatTear.revision = ++revision_;
    return s;
  }

  static FaceState dry(FaceState s) {
    s.sweatTear = SweatTearTexture{};
    return s;
  }

  void expect_tears_below_inner_corners(const FaceState& wet, const std::string& tag);

  glm::vec3 face_point(float dx, float dy) const {
    return {mid_.x + dx * iod_, mid_.y + dy * iod_, mid_.z + 0.35f * iod_};
  }

  static std::shared_ptr<const Character> character_;
  static std::unique_ptr<Renderer> renderer_;
  static std::uint64_t revision_;
  glm::vec3 mid_{0.0f};
  float iod_ = 0.06f;
};
std::shared_ptr<const Character> AutonomicFrames::character_;
std::unique_ptr<Renderer> AutonomicFrames::renderer_;
std::uint64_t AutonomicFrames::revision_ = 1u << 30;

ChannelTargets tones(float sympathetic, float parasympathetic) {
  ChannelTargets t;
  t.sympathetic = sympathetic;
  t.parasympathetic = parasympathetic;
  return t;
}

TEST_F(AutonomicFrames, SkinRednessOrdersParasympatheticNeutralSympatheticFromSynergy) {
  const FaceState base = neutral();
  const Mask skin = frames::mask_of(draw(base, DebugView::MaterialId), MaterialKind::Skin);
  ASSERT_GT(frames::count(skin), std::size_t(kW * kH / 8));
  auto redness = [&](float s, float p, const char* name) {
    FaceState st = base;
    st.effectors = synergy(s, p);
    st.sympathetic = s;
    st.parasympathetic = p;
    const Image f = draw(st);
    frames::dump(f, std::string("synergy_") + name);
    return frames::redness(f, skin);
  };
  const double flushed = redness(0, 100, "p100"), rest = redness(0, 0, "rest"),
               pale = redness(100, 0, "s100"), both = redness(100, 100, "both");
  frames::report("redness P100", flushed);
  frames::report("redness rest", rest);
  frames::report("redness S100", pale);
  frames::report("redness S100 P100", both);
  EXPECT_GT(flushed, rest * 1.03) << "P = 100 flushes the skin";
  EXPECT_GT(rest, pale * 1.03) << "S = 100 pales it";
  // Co-activation leaves the skin tone neutral (the paper). The sweat effector itself draws
  // nothing: sweat shows through the droplet texture (tested below).
  EXPECT_NEAR(both / rest, 1.0, 0.01);
}

TEST_F(AutonomicFrames, SkinRednessFollowsARunningPhysiologyAfterItsLatency) {
  const FaceState base = neutral();
  const Mask skin = frames::mask_of(draw(base, DebugView::MaterialId), MaterialKind::Skin);
  const double rest = frames::redness(draw(base), skin);
  auto redness_after = [&](float s, float p, double seconds) {
    // The texture is left out: this test is about colour, the sweat test about droplets.
    const FaceState st = dry(physiology(tones(s, p), seconds));
    return frames::redness(draw(st), skin);
  };
  // Within the 0.5 s latency of the skin tone nothing shows yet.
  EXPECT_NEAR(redness_after(0, 100, 0.3) / rest, 1.0, 0.002);
  EXPECT_NEAR(redness_after(100, 0, 0.3) / rest, 1.0, 0.002);
  // After the lag (rise 2 s, fall 4 s) the order is that of the synergy model.
  const double early = redness_after(0, 100, 2.0);
  const double flushed = redness_after(0, 100, 30.0);
  const double pale = redness_after(100, 0, 30.0);
  frames::report("redness rest", rest);
  frames::report("redness P100 at 2 s", early);
  frames::report("redness P100 at 30 s", flushed);
  frames::report("redness S100 at 30 s", pale);
  EXPECT_GT(flushed, rest * 1.03);
  EXPECT_GT(rest, pale * 1.03);
  EXPECT_GT(early, rest * 1.005) << "the flush is under way after 2 s";
  EXPECT_LT(early, flushed) << "and not yet complete";
}

TEST_F(AutonomicFrames, SweatFromPhysiologyRaisesHighlightEnergyOnTheForehead) {
  VAGUS_SKIP_WITHOUT_ICT(*character_);
  close_up(face_point(0.0f, 0.75f), 2.5f);
  const FaceState wet = physiology(tones(100, 0), 20.0);
  ASSERT_EQ(wet.sweatTear.rg.size(), std::size_t(wet.sweatTear.width) * wet.sweatTear.height * 2);
  ASSERT_FALSE(wet.sweatTear.rg.empty()) << "S = 100 for 20 s produced no sweat texture";
  const FaceState plain = dry(wet);
  const Mask skin = frames::mask_of(draw(plain, DebugView::MaterialId), MaterialKind::Skin);
  // The forehead sweat region lies above the brows (docs/PHYSIOLOGY.md, ICT layout).
  const Box forehead = frames::project_box(*renderer_, face_point(-0.55f, 1.15f),
                                           face_point(0.55f, 0.55f));
  const Mask region = frames::within(skin, forehead, kW);
  ASSERT_GT(frames::count(region), 2000u);
  const Image a = draw(plain), b = draw(wet);
  frames::dump(a, "forehead_dry");
  frames::dump(b, "forehead_wet");
  const double dryEnergy = frames::highlight_energy(a, region);
  const double wetEnergy = frames::highlight_energy(b, region);
  const double diff = frames::mean_abs_diff(a, b, region);
  frames::report("forehead highlight energy dry", dryEnergy);
  frames::report("forehead highlight energy wet", wetEnergy);
  frames::report("forehead mean abs diff", diff);
  EXPECT_GT(wetEnergy, 1.5 * dryEnergy) << "dry " << dryEnergy << ", wet " << wetEnergy;
  EXPECT_GT(diff, 0.25);
  // The sweat effector alone, without droplets, must not be what makes the difference.
  EXPECT_EQ(plain.effectors.sweat, wet.effectors.sweat);
  // Sweat follows S alone: 20 s of P = 100 leave the forehead as dry as no texture at all.
  const FaceState calm = physiology(tones(0, 100), 20.0);
  const double calmDiff = frames::mean_abs_diff(draw(dry(calm)), draw(calm), region);
  frames::report("forehead mean abs diff after P = 100", calmDiff);
  EXPECT_LT(calmDiff, 0.01);
}

// Tears in `wet` show below both inner eye corners, run down and leave the forehead alone;
// compared with the same state without its texture.
void AutonomicFrames::expect_tears_below_inner_corners(const FaceState& wet, const std::string& tag) {
  ASSERT_FALSE(wet.sweatTear.rg.empty());
  const FaceState plain = dry(wet);
  const Mask skin = frames::mask_of(draw(plain, DebugView::MaterialId), MaterialKind::Skin);
  const Image a = draw(plain), b = draw(wet);
  frames::dump(a, tag + "_dry");
  frames::dump(b, tag + "_wet");
  const Character& c = *character_;
  // Below each inner eye corner (toward the midline of each eye), down the side of the nose.
  auto below_inner_corner = [&](const glm::vec3& eye) {
    const float inward = eye.x > mid_.x ? -1.0f : 1.0f;
    const float xIn = eye.x + inward * 0.25f * iod_;
    const float z = mid_.z + 0.35f * iod_;
    return frames::within(skin,
                          frames::project_box(*renderer_, {xIn - 0.15f * iod_, eye.y - 0.12f * iod_, z},
                                              {xIn + 0.15f * iod_, eye.y - 0.9f * iod_, z}),
                          kW);
  };
  const Mask left = below_inner_corner(c.leftEye.centre);
  const Mask right = below_inner_corner(c.rightEye.centre);
  const Mask forehead = frames::within(
      skin, frames::project_box(*renderer_, face_point(-0.5f, 1.1f), face_point(0.5f, 0.6f)), kW);
  ASSERT_GT(frames::count(left), 50u);
  ASSERT_GT(frames::count(right), 50u);
  ASSERT_GT(frames::count(forehead), 50u);
  const double dLeft = frames::mean_abs_diff(a, b, left);
  const double dRight = frames::mean_abs_diff(a, b, right);
  const double dForehead = frames::mean_abs_diff(a, b, forehead);
  frames::report(tag + " mean abs diff below left inner corner", dLeft);
  frames::report(tag + " mean abs diff below right inner corner", dRight);
  frames::report(tag + " mean abs diff forehead", dForehead);
  EXPECT_GT(dLeft, 0.15) << "left cheek below the inner corner";
  EXPECT_GT(dRight, 0.15) << "right cheek below the inner corner";
  EXPECT_LT(dForehead, 0.05) << "no tears on the forehead";
  EXPECT_GT(dLeft, 10.0 * dForehead + 0.1);
  EXPECT_GT(dRight, 10.0 * dForehead + 0.1);
  // The tears run down: each path spans a good part of the box's height (0.78 interocular
  // distances), not just a bead at the corner.
  glm::vec2 eyeL, eyeR;
  ASSERT_TRUE(project_to_pixel(renderer_->camera(), kW, kH, c.leftEye.centre, eyeL));
  ASSERT_TRUE(project_to_pixel(renderer_->camera(), kW, kH, c.rightEye.centre, eyeR));
  const double iodPixels = glm::length(eyeL - eyeR);
  const int rowsLeft = frames::changed_rows(a, b, left, 1);
  const int rowsRight = frames::changed_rows(a, b, right, 1);
  frames::report(tag + " path rows left (pixels)", rowsLeft);
  frames::report(tag + " path rows right (pixels)", rowsRight);
  frames::report(tag + " interocular distance (pixels)", iodPixels);
  EXPECT_GT(rowsLeft, 0.4 * iodPixels);
  EXPECT_GT(rowsRight, 0.4 * iodPixels);
}

TEST_F(AutonomicFrames, TearsFromTheLacrimalSystemAppearBelowTheInnerEyeCorner) {
  VAGUS_SKIP_WITHOUT_ICT(*character_);
  // Open lids, no blinks: every tear wells up at the caruncle.
  ChannelTargets targets;
  targets.tearFrequency = 1.0f;
  targets.tearSide = Side::Both;
  expect_tears_below_inner_corners(physiology(targets, 6.0), "tears");
}

TEST_F(AutonomicFrames, VgTearsThroughTheRealizerAppearBelowTheEyes) {
  VAGUS_SKIP_WITHOUT_ICT(*character_);
  // The same through BML: vg:tears at one tear per second, with the oculomotor system's
  // blinks (tears then drop from the lower lid as well as from the caruncle).
  const char* xml =
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:vg=\"urn:vagus:bml:1.0\""
      " id=\"cry\"><vg:tears id=\"t1\" frequency=\"1\" side=\"BOTH\" start=\"0\" end=\"10\"/>"
      "</bml>";
  RealizerOptions options;
  options.seed = 3;
  Realizer realizer(options);
  realizer.perform(xml, 1, 0.0);
  for (int k = 0; k <= 180; ++k) realizer.step(k * kTick);
  for (const auto& ev : realizer.take_feedback())
    EXPECT_FALSE(std::holds_alternative<bml::Warning>(ev.feedback)) << to_xml(ev.feedback);
  FaceState wet = realizer.state();
  wet.sweatTear.revision = ++revision_;
  EXPECT_GT(wet.effectors.tearLine, 0.5f) << "misty eyes after 6 s of tears";
  expect_tears_below_inner_corners(wet, "vg_tears");
}

// ---------------------------------------------------------------------------------------
// Figure 6
// ---------------------------------------------------------------------------------------

struct Condition {
  const char* file;
  float sympathetic, parasympathetic;
  std::vector<std::pair<int, float>> actionUnits;
};

const std::vector<std::pair<int, float>> kHappinessAus = {{6, 1.0f}, {12, 1.0f}};
const std::vector<std::pair<int, float>> kFearAus = {{1, 0.75f}, {2, 0.75f}, {4, 0.75f},
                                                      {5, 0.75f}, {7, 0.75f}, {20, 0.38f},
                                                      {26, 0.75f}};
// Rows of the figure: happiness, fear; columns: consistent, inconsistent.
const std::array<Condition, 4> kFigure6 = {{
    {"happiness_consistent.bml", 0, 100, kHappinessAus},
    {"happiness_inconsistent.bml", 100, 0, kHappinessAus},
    {"fear_consistent.bml", 100, 0, kFearAus},
    {"fear_inconsistent.bml", 0, 100, kFearAus},
}};
constexpr double kFigure6Time = 30.0;  // the time scripts/figure6.sh renders

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Plays one Figure 6 file through the Realizer to `seconds`, as vagus-render does.
FaceState play(const Condition& c, double seconds, std::vector<std::string>* warnings,
               bool instant = false) {
  const std::string xml = read_text(std::string(VAGUS_FIGURE6_DIR) + "/" + c.file);
  EXPECT_FALSE(xml.empty()) << c.file;
  RealizerOptions options;
  options.seed = 1;
  options.instantPhysiology = instant;
  Realizer realizer(options);
  realizer.perform(xml, 1, 0.0);
  const auto ticks = static_cast<int>(std::lround(seconds / kTick));
  for (int k = 0; k <= ticks; ++k) realizer.step(k * kTick);
  for (const auto& ev : realizer.take_feedback())
    if (std::holds_alternative<bml::Warning>(ev.feedback) && warnings)
      warnings->push_back(to_xml(ev.feedback));
  return realizer.state();
}

TEST(Figure6Bml, HoldsExactlyTheFigureActionUnitsAndSettledTones) {
  for (const Condition& c : kFigure6) {
    SCOPED_TRACE(c.file);
    std::vector<std::string> warnings;
    const FaceState s = play(c, kFigure6Time, &warnings);
    for (const std::string& w : warnings) ADD_FAILURE() << "warning: " << w;
    std::set<int> expected;
    for (const auto& [au, amount] : c.actionUnits) {
      expected.insert(au);
      EXPECT_NEAR(s.actionUnits.get(au, Side::Left), amount, 1e-4) << "AU" << au;
      EXPECT_NEAR(s.actionUnits.get(au, Side::Right), amount, 1e-4) << "AU" << au;
    }
    for (int au = 1; au <= kMaxActionUnit; ++au)
      if (!expected.count(au)) {
        EXPECT_EQ(s.actionUnits.left[static_cast<std::size_t>(au)], 0.0f) << "AU" << au;
        EXPECT_EQ(s.actionUnits.right[static_cast<std::size_t>(au)], 0.0f) << "AU" << au;
      }
    EXPECT_FLOAT_EQ(s.sympathetic, c.sympathetic);
    EXPECT_FLOAT_EQ(s.parasympathetic, c.parasympathetic);
    // Settled: the effectors are the direct mapping of the paper (to 1 %).
    const Effectors direct = synergy(c.sympathetic, c.parasympathetic);
    EXPECT_NEAR(s.effectors.skinTone, direct.skinTone, 0.01);
    EXPECT_NEAR(s.effectors.pupil, direct.pupil, 0.01);
    EXPECT_NEAR(s.effectors.scleraRedness, direct.scleraRedness, 0.01);
    EXPECT_NEAR(s.effectors.sweat, direct.sweat, 0.01);
    EXPECT_LT(s.leftEye.lidClosure, 0.1f) << "no blink in the still";
    EXPECT_LT(s.rightEye.lidClosure, 0.1f) << "no blink in the still";
    std::size_t sweatTexels = 0;
    for (std::size_t i = 1; i < s.sweatTear.rg.size(); i += 2) sweatTexels += s.sweatTear.rg[i] > 0;
    if (c.sympathetic > 0.0f)
      EXPECT_GT(sweatTexels, 500u) << "S = 100 for 30 s: sweat on the face";
    else
      EXPECT_EQ(sweatTexels, 0u) << "no sweat without sympathetic tone";
  }
}

TEST(Figure6Bml, TheSettledStillEqualsThePapersDirectMapping) {
  // The paper's figure is the direct mapping (no dynamics). With instant physiology the
  // files reach it as soon as the tone shifts and Action Units are complete (1 s); with the
  // body's dynamics the still at kFigure6Time must show the same signs.
  for (const Condition& c : kFigure6) {
    SCOPED_TRACE(c.file);
    const FaceState direct = play(c, 1.0, nullptr, /*instant=*/true);
    const FaceState settled = play(c, kFigure6Time, nullptr);
    for (int e = 0; e < kEffectorCount; ++e) {
      const auto effector = static_cast<Effector>(e);
      if (effector == Effector::TearLine) continue;
      EXPECT_NEAR(settled.effectors[effector], direct.effectors[effector], 0.01)
          << kEffectorNames[static_cast<std::size_t>(e)];
    }
    for (const auto& [au, amount] : c.actionUnits)
      EXPECT_FLOAT_EQ(direct.actionUnits.get(au), settled.actionUnits.get(au)) << "AU" << au;
  }
}

TEST_F(AutonomicFrames, Figure6ConditionsDifferInSkinRednessAndPupilArea) {
  struct Measured {
    double redness = 0.0;
    double pupil = 0.0;  // dark pixels inside the left iris
  };
  std::array<Measured, 4> m;
  for (std::size_t i = 0; i < kFigure6.size(); ++i) {
    SCOPED_TRACE(kFigure6[i].file);
    FaceState s = play(kFigure6[i], kFigure6Time, nullptr);
    s.sweatTear.revision = ++revision_;
    renderer_->set_view(CameraView::Front);
    const Mask skin = frames::mask_of(draw(s, DebugView::MaterialId), MaterialKind::Skin);
    const Image f = draw(s);
    frames::dump(f, std::string("figure6_") + std::to_string(i));
    m[i].redness = frames::redness(f, skin);
    const Character& c = *character_;
    close_up(c.leftEye.centre + glm::vec3(0.0f, 0.0f, c.leftEye.radius), 9.0f);
    const Mask iris = frames::mask_of(draw(s, DebugView::MaterialId), MaterialKind::Iris);
    ASSERT_GT(frames::count(iris), 500u);
    const Image eye = draw(s);
    frames::dump(eye, std::string("figure6_eye_") + std::to_string(i));
    m[i].pupil = static_cast<double>(frames::dark_pixels(eye, iris));
  }
  for (std::size_t i = 0; i < m.size(); ++i) {
    frames::report(std::string(kFigure6[i].file) + " skin redness", m[i].redness);
    frames::report(std::string(kFigure6[i].file) + " pupil pixels", m[i].pupil);
  }
  const Measured &hc = m[0], &hi = m[1], &fc = m[2], &fi = m[3];
  // Happiness: consistent (P = 100) is redder with smaller pupils than inconsistent (S = 100).
  EXPECT_GT(hc.redness, hi.redness * 1.05);
  EXPECT_LT(hc.pupil * 2.0, hi.pupil) << hc.pupil << " vs " << hi.pupil;
  // Fear: consistent (S = 100) is paler with larger pupils than inconsistent (P = 100).
  EXPECT_LT(fc.redness * 1.05, fi.redness);
  EXPECT_GT(fc.pupil, 2.0 * fi.pupil) << fc.pupil << " vs " << fi.pupil;
  // The same tones give the same signs across expressions: the diagonals pair up.
  EXPECT_GT(hc.redness, fc.redness * 1.05);
  EXPECT_GT(fi.redness, hi.redness * 1.05);
}

}  // namespace
}  // namespace vagus
