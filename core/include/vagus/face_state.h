// FaceState: the single contract between the realizer and the renderer.
//
// Plain data, no behaviour. The realizer fills one per tick (Realizer::step); the renderer
// draws it; sidecars serialise it. Units and conventions, used everywhere in Vagus:
//  - Character space: metres, +Y up, +Z out of the face toward the viewer, +X to the
//    character's LEFT. The camera sits on +Z looking at the face.
//  - Angles in radians. Eye yaw > 0 turns the eye to the character's left, pitch > 0 up.
//    Head yaw > 0 turns to the character's left, pitch > 0 tilts up, roll > 0 tilts the
//    top of the head toward the character's left shoulder.
//  - Action Unit intensities 0..1 (0..100 in the UI), per side.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace vagus {

enum class Side : std::uint8_t { Both, Left, Right };

// FACS numbers Action Units 1..99 (head and eye codes from 51 on). Arrays are indexed by the
// number itself, so they hold kActionUnitSlots entries and index 0 is unused.
inline constexpr int kMaxActionUnit = 99;
inline constexpr int kActionUnitSlots = kMaxActionUnit + 1;

struct ActionUnits {
  std::array<float, kActionUnitSlots> left{};
  std::array<float, kActionUnitSlots> right{};

  float get(int au, Side side = Side::Both) const {
    if (au <= 0 || au > kMaxActionUnit) return 0.0f;
    switch (side) {
      case Side::Left: return left[au];
      case Side::Right: return right[au];
      case Side::Both: break;
    }
    return 0.5f * (left[au] + right[au]);
  }
  void set(int au, Side side, float value) {
    if (au <= 0 || au > kMaxActionUnit) return;
    if (side != Side::Right) left[au] = value;
    if (side != Side::Left) right[au] = value;
  }
};

// The autonomic effectors of the synergy model, each 0..1.
enum class Effector : std::uint8_t { SkinTone, Pupil, ScleraRedness, Sweat, TearLine };
inline constexpr int kEffectorCount = 5;
// BML names (vg:effector name="..."), in Effector order.
inline constexpr std::array<const char*, kEffectorCount> kEffectorNames = {
    "skinTone", "pupil", "scleraRedness", "sweat", "tearLine"};

struct Effectors {
  float skinTone = 0.5f;       // 0 pale, 0.5 neutral, 1 flushed
  float pupil = 0.5f;          // 0 constricted, 0.5 neutral, 1 dilated (shader parameter)
  float scleraRedness = 0.5f;  // 0 pale, 0.5 neutral, 1 reddened
  float sweat = 0.0f;          // 0 dry .. 1 maximal sweating
  float tearLine = 0.0f;       // reflectivity of the lacrimal fluid ("misty eyes")

  float& operator[](Effector e) {
    switch (e) {
      case Effector::SkinTone: return skinTone;
      case Effector::Pupil: return pupil;
      case Effector::ScleraRedness: return scleraRedness;
      case Effector::Sweat: return sweat;
      case Effector::TearLine: break;
    }
    return tearLine;
  }
  float operator[](Effector e) const { return const_cast<Effectors&>(*this)[e]; }
};

struct Vec3f {
  float x = 0.0f, y = 0.0f, z = 0.0f;
};

struct EyeState {
  float yaw = 0.0f;          // radians
  float pitch = 0.0f;        // radians
  float lidClosure = 0.0f;   // 0 open .. 1 closed (blinks and AU43/45/46 merged)
};

// The six scalars of the two eyes, in this order: the eye tracks of a clip and direct eye
// control (ChannelTargets::eyeOverride) index them so.
enum class EyeChannel : std::uint8_t { LeftYaw, LeftPitch, LeftLid, RightYaw, RightPitch, RightLid };
inline constexpr int kEyeChannelCount = 6;

struct HeadPose {
  float yaw = 0.0f, pitch = 0.0f, roll = 0.0f;  // radians
};

// Red: tears, green: sweat, in the character's UV space; row 0 is v = 0.
struct SweatTearTexture {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rg;  // width * height * 2 bytes, or empty for "nothing"
  std::uint64_t revision = 0;    // bumped whenever the content changes
};

struct FaceState {
  double time = 0.0;            // realizer clock, seconds
  std::uint64_t seed = 0;       // seed of every stochastic process that made this state
  ActionUnits actionUnits;      // final AU intensities (behaviours + blinks + visemes)
  float sympathetic = 0.0f;     // current tones, 0..100
  float parasympathetic = 0.0f;
  Effectors effectors;          // after dynamics, overrides and the light reflex
  float pupilDiameterMm = 4.0f; // physical diameter behind effectors.pupil
  float luminance = 100.0f;     // scene luminance, cd/m2 (vg:light)
  EyeState leftEye, rightEye;
  Vec3f gazeTarget{0.0f, 0.0f, 1.0f};  // character space, what the eyes converge on
  HeadPose head;
  std::uint64_t blinkCount = 0;  // blinks begun so far (every one, however short the tick)
  std::vector<float> identity;  // weights of the character's identity (PCA) modes
  SweatTearTexture sweatTear;
  std::string character;        // name of the character this state was made for
};

// A copy without the sweat/tear map's pixels (its size and revision kept): what the face
// channels and the live renderer's change test read, for the price of the small fields. Every
// field but sweatTear.rg is copied.
inline FaceState without_map_pixels(const FaceState& s) {
  FaceState c;
  c.time = s.time;
  c.seed = s.seed;
  c.actionUnits = s.actionUnits;
  c.sympathetic = s.sympathetic;
  c.parasympathetic = s.parasympathetic;
  c.effectors = s.effectors;
  c.pupilDiameterMm = s.pupilDiameterMm;
  c.luminance = s.luminance;
  c.leftEye = s.leftEye;
  c.rightEye = s.rightEye;
  c.gazeTarget = s.gazeTarget;
  c.head = s.head;
  c.blinkCount = s.blinkCount;
  c.identity = s.identity;
  c.sweatTear.width = s.sweatTear.width;
  c.sweatTear.height = s.sweatTear.height;
  c.sweatTear.revision = s.sweatTear.revision;
  c.character = s.character;
  return c;
}

}  // namespace vagus
