// Each Action Unit at FACS intensity E moves the face where the FACS manual says it acts, in
// the direction it says, and leaves the rest still: measured on the ICT-FaceKit head (the full
// asset, else the compact copy that ships in data/assets) at its 68 iBUG landmarks
// (data/assets/characters/ict-facekit-light.landmarks.json). A mapping that does nothing, or
// the wrong thing, fails here. The appearance each row checks is written in docs/EXPRESSIONS.md.
#include <cmath>
#include <cstdio>
#include <fstream>

#include <nlohmann/json.hpp>

#include "fixtures.h"
#include "vagus/rig.h"

namespace vagus {
namespace {

namespace fs = std::filesystem;

// iBUG 300-W landmark numbers; the character's right has the lower numbers.
enum Landmark : int {
  kChin = 8,
  kBrowRightOuter = 17, kBrowRightMid = 19, kBrowRightInner = 21,
  kBrowLeftInner = 22, kBrowLeftMid = 24, kBrowLeftOuter = 26,
  kNoseWingRight = 31, kNoseWingLeft = 35,
  kLidUpperRight1 = 37, kLidUpperRight2 = 38, kLidLowerRight1 = 40, kLidLowerRight2 = 41,
  kLidUpperLeft1 = 43, kLidUpperLeft2 = 44, kLidLowerLeft1 = 46, kLidLowerLeft2 = 47,
  kMouthCornerRight = 48, kUpperLipRight = 50, kUpperLipTop = 51, kUpperLipLeft = 52,
  kMouthCornerLeft = 54, kLowerLipBottom = 57, kInnerUpperLip = 62, kInnerLowerLip = 66,
};

struct Face {
  Character character;
  std::vector<std::uint32_t> landmarks;  // 68 vertex indices
};

const Face* ict_face() {
  static const std::optional<Face> face = []() -> std::optional<Face> {
    std::string log;
    auto c = load_character("ict", &log);
    if (!c) return std::nullopt;
    std::ifstream in(bundled_assets_dir() / "characters" / "ict-facekit-light.landmarks.json");
    if (!in) return std::nullopt;
    const auto j = nlohmann::json::parse(in);
    Face f{std::move(*c), j.at("vertices").get<std::vector<std::uint32_t>>()};
    if (f.landmarks.size() != 68) return std::nullopt;
    return f;
  }();
  return face ? &*face : nullptr;
}

// Landmark displacements (mm) of `state` against the neutral face.
class Displacement {
 public:
  Displacement(const Face& face, const FaceState& state) : face_(face) {
    CharacterRig rig(face.character, *default_au_mapping(face.character, nullptr));
    FaceState neutral;
    neutral.identity.clear();
    const auto rest = rig.update(neutral).positions;
    const auto& moved = rig.update(state).positions;
    for (std::uint32_t v : face.landmarks) d_.push_back((moved[v] - rest[v]) * 1000.0f);
  }
  glm::vec3 at(int landmark) const { return d_[static_cast<std::size_t>(landmark)]; }
  float up(int a, int b) const { return 0.5f * (at(a).y + at(b).y); }
  // Movement away from the midline (mm), the mean of a right and a left landmark.
  float outward(int right, int left) const { return 0.5f * (-at(right).x + at(left).x); }
  float size(int landmark) const { return glm::length(at(landmark)); }
  // The largest movement of a group of landmarks.
  float largest(std::initializer_list<int> group) const {
    float m = 0.0f;
    for (int l : group) m = std::max(m, size(l));
    return m;
  }
  float mouth() const {
    return largest({kMouthCornerRight, kMouthCornerLeft, kUpperLipTop, kLowerLipBottom, kChin});
  }
  float brows() const {
    return largest({kBrowRightOuter, kBrowRightMid, kBrowRightInner, kBrowLeftInner,
                    kBrowLeftMid, kBrowLeftOuter});
  }

 private:
  const Face& face_;
  std::vector<glm::vec3> d_;
};

Displacement at_e(const Face& face, int au) {
  FaceState s;
  s.identity.clear();
  s.actionUnits.set(au, Side::Both, 1.0f);
  return Displacement(face, s);
}

// What stays still: upper-face AUs leave the mouth, lower-face AUs the brows (mm).
constexpr float kStill = 0.3f;

#define VAGUS_REQUIRE_ICT_FACE(var)                                                    \
  const Face* var = ict_face();                                                        \
  if (!var) GTEST_SKIP() << "no ICT-FaceKit head (full or compact) and landmarks"

TEST(AuAppearance, BrowActionUnits) {
  VAGUS_REQUIRE_ICT_FACE(face);
  {  // AU1: the inner corners of the brows rise, more than the outer.
    const auto d = at_e(*face, 1);
    std::printf("AU1 inner up %.2f outer up %.2f mouth %.2f\n", d.up(kBrowRightInner, kBrowLeftInner),
                d.up(kBrowRightOuter, kBrowLeftOuter), d.mouth());
    EXPECT_GT(d.up(kBrowRightInner, kBrowLeftInner), 3.0f);
    EXPECT_GT(d.up(kBrowRightInner, kBrowLeftInner), 1.5f * d.up(kBrowRightOuter, kBrowLeftOuter));
    EXPECT_LT(d.mouth(), kStill);
  }
  {  // AU2: the outer parts rise, more than the inner corners.
    const auto d = at_e(*face, 2);
    std::printf("AU2 inner up %.2f outer up %.2f mouth %.2f\n", d.up(kBrowRightInner, kBrowLeftInner),
                d.up(kBrowRightOuter, kBrowLeftOuter), d.mouth());
    EXPECT_GT(d.up(kBrowRightOuter, kBrowLeftOuter), 3.0f);
    EXPECT_GT(d.up(kBrowRightOuter, kBrowLeftOuter), 1.5f * d.up(kBrowRightInner, kBrowLeftInner));
    EXPECT_LT(d.mouth(), kStill);
  }
  {  // AU4: the brows lower and are drawn together.
    const auto d = at_e(*face, 4);
    std::printf("AU4 brow up %.2f inner outward %.2f mouth %.2f\n", d.up(kBrowRightMid, kBrowLeftMid),
                d.outward(kBrowRightInner, kBrowLeftInner), d.mouth());
    EXPECT_LT(d.up(kBrowRightMid, kBrowLeftMid), -2.5f);
    EXPECT_LT(d.outward(kBrowRightInner, kBrowLeftInner), -1.0f);
    EXPECT_LT(d.mouth(), kStill);
  }
}

TEST(AuAppearance, LidAndCheekActionUnits) {
  VAGUS_REQUIRE_ICT_FACE(face);
  const auto upperLid = [](const Displacement& d) {
    return 0.25f * (d.at(kLidUpperRight1).y + d.at(kLidUpperRight2).y + d.at(kLidUpperLeft1).y +
                    d.at(kLidUpperLeft2).y);
  };
  const auto lowerLid = [](const Displacement& d) {
    return 0.25f * (d.at(kLidLowerRight1).y + d.at(kLidLowerRight2).y + d.at(kLidLowerLeft1).y +
                    d.at(kLidLowerLeft2).y);
  };
  {  // AU5: the upper lid rises.
    const auto d = at_e(*face, 5);
    std::printf("AU5 upper lid %.2f lower lid %.2f mouth %.2f\n", upperLid(d), lowerLid(d), d.mouth());
    EXPECT_GT(upperLid(d), 1.5f);
    EXPECT_LT(d.mouth(), kStill);
  }
  {  // AU6: the cheeks rise and push the lower lids up.
    const auto d = at_e(*face, 6);
    std::printf("AU6 lower lid %.2f brows %.2f\n", lowerLid(d), d.brows());
    EXPECT_GT(lowerLid(d), 0.8f);
  }
  {  // AU7: the lower lids rise and tighten; the upper lids stay up.
    const auto d = at_e(*face, 7);
    std::printf("AU7 upper lid %.2f lower lid %.2f mouth %.2f\n", upperLid(d), lowerLid(d), d.mouth());
    EXPECT_GT(lowerLid(d), 1.0f);
    EXPECT_GT(lowerLid(d), upperLid(d));
    EXPECT_LT(d.mouth(), kStill);
  }
  {  // AU43: the eyes close: the upper lids come down most of the eye's opening.
    const auto d = at_e(*face, 43);
    std::printf("AU43 upper lid %.2f mouth %.2f\n", upperLid(d), d.mouth());
    EXPECT_LT(upperLid(d), -5.0f);
    EXPECT_LT(d.mouth(), kStill);
  }
  {  // AU9: the nose wrinkles and its wings rise.
    const auto d = at_e(*face, 9);
    std::printf("AU9 nose wings up %.2f\n", d.up(kNoseWingRight, kNoseWingLeft));
    EXPECT_GT(d.up(kNoseWingRight, kNoseWingLeft), 1.0f);
  }
}

TEST(AuAppearance, MouthActionUnits) {
  VAGUS_REQUIRE_ICT_FACE(face);
  {  // AU10: the upper lip rises, the nasolabial furrow deepens and the nostril wings widen
     // and rise (an everted lip alone, ICT's mouthShrugUpper, does not move them).
    const auto d = at_e(*face, 10);
    std::printf("AU10 upper lip up %.2f nose wings up %.2f out %.2f brows %.2f\n",
                d.up(kUpperLipRight, kUpperLipLeft), d.up(kNoseWingRight, kNoseWingLeft),
                d.outward(kNoseWingRight, kNoseWingLeft), d.brows());
    EXPECT_GT(d.up(kUpperLipRight, kUpperLipLeft), 1.5f);
    EXPECT_GT(d.up(kNoseWingRight, kNoseWingLeft) + d.outward(kNoseWingRight, kNoseWingLeft), 3.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU11: zygomaticus minor deepens the nasolabial furrow and raises the upper lip slightly,
     // its lateral part most, up and out toward the cheekbone; much less than AU10, with the
     // nostril wings nearly still (so AU11 does not read as AU10).
    const auto d11 = at_e(*face, 11);
    const auto d10 = at_e(*face, 10);
    const float lip11 = d11.up(kUpperLipRight, kUpperLipLeft);
    const float lip10 = d10.up(kUpperLipRight, kUpperLipLeft);
    const float wings11 = d11.up(kNoseWingRight, kNoseWingLeft);
    const float wings10 = d10.up(kNoseWingRight, kNoseWingLeft);
    std::printf("AU11 upper lip up %.2f (AU10 %.2f) centre %.2f out %.2f nose wings up %.2f "
                "(AU10 %.2f) brows %.2f\n",
                lip11, lip10, d11.at(kUpperLipTop).y, d11.outward(kUpperLipRight, kUpperLipLeft),
                wings11, wings10, d11.brows());
    EXPECT_GT(lip11, 0.5f);
    EXPECT_LT(lip11, 0.5f * lip10);
    EXPECT_GT(lip11, d11.at(kUpperLipTop).y) << "the lateral upper lip rises more than its centre";
    EXPECT_GT(d11.outward(kUpperLipRight, kUpperLipLeft), 0.0f);
    EXPECT_LT(wings11, 0.35f * wings10);
    EXPECT_LT(d11.brows(), kStill);
  }
  {  // AU12: the lip corners are pulled up and back, out toward the cheekbones.
    const auto d = at_e(*face, 12);
    std::printf("AU12 corners up %.2f out %.2f brows %.2f\n", d.up(kMouthCornerRight, kMouthCornerLeft),
                d.outward(kMouthCornerRight, kMouthCornerLeft), d.brows());
    EXPECT_GT(d.up(kMouthCornerRight, kMouthCornerLeft), 3.0f);
    EXPECT_GT(d.outward(kMouthCornerRight, kMouthCornerLeft), 3.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU15: the lip corners are pulled down.
    const auto d = at_e(*face, 15);
    std::printf("AU15 corners up %.2f brows %.2f\n", d.up(kMouthCornerRight, kMouthCornerLeft), d.brows());
    EXPECT_LT(d.up(kMouthCornerRight, kMouthCornerLeft), -2.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU17: the chin boss pushes the lower lip up.
    const auto d = at_e(*face, 17);
    std::printf("AU17 lower lip up %.2f brows %.2f\n", d.at(kLowerLipBottom).y, d.brows());
    EXPECT_GT(d.at(kLowerLipBottom).y, 1.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU20: the lips are stretched sideways: the corners go out (and a little down).
    const auto d = at_e(*face, 20);
    std::printf("AU20 corners out %.2f up %.2f brows %.2f\n", d.outward(kMouthCornerRight, kMouthCornerLeft),
                d.up(kMouthCornerRight, kMouthCornerLeft), d.brows());
    EXPECT_GT(d.outward(kMouthCornerRight, kMouthCornerLeft), 3.0f);
    EXPECT_LT(d.up(kMouthCornerRight, kMouthCornerLeft), 1.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  const auto redHeight = [](const Displacement& d) {  // change of both lips' red heights
    return (d.at(kUpperLipTop).y - d.at(kInnerUpperLip).y) + (d.at(kInnerLowerLip).y - d.at(kLowerLipBottom).y);
  };
  {  // AU23: the lips tighten and their red narrows.
    const auto d = at_e(*face, 23);
    std::printf("AU23 red height %.2f brows %.2f\n", redHeight(d), d.brows());
    EXPECT_LT(redHeight(d), -1.5f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU25: the lips part.
    const auto d = at_e(*face, 25);
    const float gap = d.at(kInnerUpperLip).y - d.at(kInnerLowerLip).y;
    std::printf("AU25 lip gap %.2f brows %.2f\n", gap, d.brows());
    EXPECT_GT(gap, 2.0f);
    EXPECT_LT(d.brows(), kStill);
  }
  {  // AU26: the jaw drops.
    const auto d = at_e(*face, 26);
    std::printf("AU26 chin up %.2f brows %.2f\n", d.at(kChin).y, d.brows());
    EXPECT_LT(d.at(kChin).y, -5.0f);
    EXPECT_LT(d.brows(), kStill);
  }
}

}  // namespace
}  // namespace vagus
