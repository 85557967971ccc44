// Key-frame clips: interpolation (step, linear, Bezier against hand-computed values), sampling,
// the reader's errors, the writer's exact round trip and the library.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "expressions_test_support.h"
#include "vagus/clip.h"

namespace vagus {
namespace {

using test::TempDir;

ClipTrack track(std::vector<ClipKey> keys, TrackKind kind = TrackKind::ActionUnit) {
  ClipTrack t;
  t.kind = kind;
  if (kind == TrackKind::ActionUnit) t.au = 12;
  t.keys = std::move(keys);
  return t;
}

ClipKey key(double time, float value, Interpolation i = Interpolation::Linear,
            std::optional<BezierHandle> in = std::nullopt,
            std::optional<BezierHandle> out = std::nullopt) {
  return ClipKey{time, value, i, in, out};
}

TEST(ClipTrack, StepHoldsUntilTheNextKey) {
  const auto t = track({key(1.0, 0.2f, Interpolation::Step), key(2.0, 0.8f, Interpolation::Step)});
  EXPECT_FLOAT_EQ(t.value_at(0.0), 0.2f);   // held before the first key
  EXPECT_FLOAT_EQ(t.value_at(1.0), 0.2f);
  EXPECT_FLOAT_EQ(t.value_at(1.999), 0.2f);
  EXPECT_FLOAT_EQ(t.value_at(2.0), 0.8f);
  EXPECT_FLOAT_EQ(t.value_at(50.0), 0.8f);  // held after the last
}

TEST(ClipTrack, LinearInterpolates) {
  const auto t = track({key(0.0, 0.0f), key(2.0, 1.0f), key(3.0, 0.5f)});
  EXPECT_FLOAT_EQ(t.value_at(0.5), 0.25f);
  EXPECT_FLOAT_EQ(t.value_at(2.0), 1.0f);
  EXPECT_FLOAT_EQ(t.value_at(2.5), 0.75f);
  EXPECT_FLOAT_EQ(t.value_at(3.0), 0.5f);
}

TEST(ClipTrack, MixedInterpolationPerKey) {
  const auto t = track({key(0.0, 0.0f, Interpolation::Step), key(1.0, 1.0f, Interpolation::Linear),
                        key(2.0, 0.0f)});
  EXPECT_FLOAT_EQ(t.value_at(0.5), 0.0f);
  EXPECT_FLOAT_EQ(t.value_at(1.5), 0.5f);
}

// Handles a third of the segment long make x(s) linear (x = t0 + s dt), so the value is the
// plain cubic: flat handles give v(s) = v0 + (v1 - v0)(3 s^2 - 2 s^3).
TEST(ClipTrack, BezierWithThirdHandlesIsTheSmoothstepCubic) {
  const auto explicitHandles = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt,
                                          BezierHandle{1.0 / 3.0, 0.0}),
                                      key(1.0, 1.0f, Interpolation::Bezier, BezierHandle{-1.0 / 3.0, 0.0})});
  const auto defaultHandles = track({key(0.0, 0.0f, Interpolation::Bezier), key(1.0, 1.0f)});
  for (double s : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0}) {
    const double expected = 3 * s * s - 2 * s * s * s;
    EXPECT_NEAR(explicitHandles.value_at(s), expected, 1e-6) << s;
    EXPECT_NEAR(defaultHandles.value_at(s), expected, 1e-6) << s;
  }
  EXPECT_NEAR(explicitHandles.value_at(0.25), 0.15625, 1e-6);  // 3/16 - 2/64
}

// A sloped out handle, computed by hand.
TEST(ClipTrack, BezierSlopedHandlesByHand) {
  // Segment (0, 0) -> (3, 1) with out (1, 0.3) and in (-1, 0): x(s) = 3 s (linear again).
  const auto t = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt, BezierHandle{1.0, 0.3}),
                        key(3.0, 1.0f, Interpolation::Bezier, BezierHandle{-1.0, 0.0})});
  // v(s) = 3 (1-s)^2 s 0.3 + 3 (1-s) s^2 1 + s^3
  auto v = [](double s) { return 0.9 * (1 - s) * (1 - s) * s + 3 * (1 - s) * s * s + s * s * s; };
  for (double s : {0.2, 0.5, 0.8}) EXPECT_NEAR(t.value_at(3.0 * s), v(s), 1e-6) << s;
  EXPECT_NEAR(t.value_at(1.5), 0.6125, 1e-6);  // 0.9/8 + 3/8 + 1/8
}

// Unequal handles make time non-linear in s: at s = 0.5 with out (0.5, 0.5) and in (-0.1, 0)
// on (0, 0) -> (1, 1): x = 0.1875 + 0.3375 + 0.125 = 0.65, v = 0.1875 + 0.375 + 0.125 = 0.6875.
TEST(ClipTrack, BezierNonLinearTimeByHand) {
  const auto t = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt, BezierHandle{0.5, 0.5}),
                        key(1.0, 1.0f, Interpolation::Bezier, BezierHandle{-0.1, 0.0})});
  EXPECT_NEAR(t.value_at(0.65), 0.6875, 1e-6);
  // s = 0.25: x = 3(.5625)(.25)(.5) + 3(.75)(.0625)(.9) + .015625 = 0.2109375 + 0.1265625 +
  // 0.015625 = 0.353125; v = 0.2109375 + 0.140625 + 0.015625 = 0.3671875.
  EXPECT_NEAR(t.value_at(0.353125), 0.3671875, 1e-6);
}

TEST(ClipTrack, OverlongHandleIsShortenedAlongItsSlope) {
  const auto overlong = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt, BezierHandle{2.0, 2.0}),
                               key(1.0, 1.0f, Interpolation::Bezier, BezierHandle{-0.2, 0.0})});
  const auto clamped = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt, BezierHandle{1.0, 1.0}),
                              key(1.0, 1.0f, Interpolation::Bezier, BezierHandle{-0.2, 0.0})});
  for (double t = 0.0; t <= 1.0; t += 0.05) EXPECT_FLOAT_EQ(overlong.value_at(t), clamped.value_at(t));
}

Clip full_clip() {
  Clip clip;
  clip.name = "all_channels";
  clip.description = "every kind of track";
  ClipTrack au = track({key(0.0, 0.0f, Interpolation::Bezier, std::nullopt, BezierHandle{0.1, 0.05}),
                        key(0.7, 0.9f, Interpolation::Step, BezierHandle{-0.2, 0.0}),
                        key(1.3, 0.3f), key(2.0, 0.0f)});
  au.au = 6;
  au.side = Side::Left;
  clip.tracks.push_back(au);
  ClipTrack tone = track({key(0.0, 10.0f), key(1.0, 77.7f)}, TrackKind::Tone);
  tone.tone = Tone::Parasympathetic;
  clip.tracks.push_back(tone);
  ClipTrack eff = track({key(0.0, 0.5f), key(1.0, 0.9f)}, TrackKind::Effector);
  eff.effector = Effector::Pupil;
  clip.tracks.push_back(eff);
  ClipTrack sweat = track({key(0.5, 0.0f), key(1.5, 0.6f)}, TrackKind::Effector);
  sweat.effector = Effector::Sweat;
  clip.tracks.push_back(sweat);
  ClipTrack head = track({key(0.0, 0.0f, Interpolation::Bezier), key(1.0, -12.5f)}, TrackKind::Head);
  head.axis = HeadAxis::Roll;
  clip.tracks.push_back(head);
  clip.gaze.push_back({0.0, "", Vec3f{0.1f, 0.2f, 1.0f}, Interpolation::Linear});
  clip.gaze.push_back({1.0, "", Vec3f{-0.3f, 0.0f, 0.8f}, Interpolation::Step});
  clip.gaze.push_back({1.5, "listener", std::nullopt, Interpolation::Step});
  return clip;
}

TEST(Clip, SampleScalesEachChannelAsDocumented) {
  const Clip clip = full_clip();
  const ClipSample s = clip.sample(1.0, 0.5f);
  ASSERT_EQ(s.actionUnits.size(), 1u);
  EXPECT_EQ(s.actionUnits[0].au, 6);
  EXPECT_EQ(s.actionUnits[0].side, Side::Left);
  EXPECT_FLOAT_EQ(s.actionUnits[0].value, 0.45f);  // step segment holds 0.9, x 0.5
  EXPECT_FALSE(s.sympathetic.has_value());
  ASSERT_TRUE(s.parasympathetic.has_value());
  EXPECT_FLOAT_EQ(*s.parasympathetic, 77.7f * 0.5f);
  // Effectors scale about their neutral value: pupil 0.5 + 0.5 (0.9 - 0.5), sweat about 0.
  EXPECT_FLOAT_EQ(s.effectors[static_cast<int>(Effector::Pupil)], 0.7f);
  EXPECT_FLOAT_EQ(s.effectors[static_cast<int>(Effector::Sweat)], 0.15f);
  EXPECT_TRUE(std::isnan(s.effectors[static_cast<int>(Effector::SkinTone)]));
  ASSERT_TRUE(s.headRoll.has_value());
  EXPECT_FALSE(s.headYaw.has_value());
  EXPECT_NEAR(*s.headRoll, -12.5 * std::numbers::pi / 180.0 * 0.5, 1e-6);
  // Gaze is not scaled; a linear point key moves toward the next point.
  ASSERT_TRUE(s.gaze && s.gaze->position);
  EXPECT_FLOAT_EQ(s.gaze->position->x, -0.3f);
  const ClipSample mid = clip.sample(0.5, 1.0f);
  EXPECT_FLOAT_EQ(mid.gaze->position->x, -0.1f);
  EXPECT_FLOAT_EQ(mid.gaze->position->z, 0.9f);
  const ClipSample late = clip.sample(1.7, 1.0f);
  EXPECT_EQ(late.gaze->target, "listener");
  EXPECT_FALSE(late.gaze->position.has_value());
  EXPECT_DOUBLE_EQ(clip.duration(), 2.0);
  // amount is clamped to 0..1.
  EXPECT_FLOAT_EQ(clip.sample(1.0, 4.0f).actionUnits[0].value, 0.9f);
  EXPECT_FLOAT_EQ(clip.sample(1.0, -1.0f).actionUnits[0].value, 0.0f);
}

TEST(Clip, WriteReadRoundTripIsExact) {
  const Clip clip = full_clip();
  const std::string text = write_clip(clip);
  const ClipReadResult r = read_clip(text, "round.json");
  for (const auto& i : r.issues) ADD_FAILURE() << i.to_string();
  ASSERT_TRUE(r.clip.has_value());
  const Clip& back = *r.clip;
  EXPECT_EQ(back.name, clip.name);
  EXPECT_EQ(back.description, clip.description);
  ASSERT_EQ(back.tracks.size(), clip.tracks.size());
  for (std::size_t i = 0; i < clip.tracks.size(); ++i) {
    const auto& a = clip.tracks[i];
    const auto& b = back.tracks[i];
    EXPECT_EQ(a.kind, b.kind);
    EXPECT_EQ(a.au, b.au);
    EXPECT_EQ(a.side, b.side);
    ASSERT_EQ(a.keys.size(), b.keys.size());
    for (std::size_t k = 0; k < a.keys.size(); ++k) {
      EXPECT_EQ(a.keys[k].time, b.keys[k].time);
      EXPECT_EQ(a.keys[k].value, b.keys[k].value);
      EXPECT_EQ(a.keys[k].interpolation, b.keys[k].interpolation);
      EXPECT_EQ(a.keys[k].in.has_value(), b.keys[k].in.has_value());
      EXPECT_EQ(a.keys[k].out.has_value(), b.keys[k].out.has_value());
      if (a.keys[k].out) {
        EXPECT_EQ(a.keys[k].out->dv, b.keys[k].out->dv);
      }
    }
  }
  // Bit-exact samples everywhere.
  for (double t = -0.5; t <= 2.5; t += 0.01) {
    const ClipSample x = clip.sample(t, 0.8f), y = back.sample(t, 0.8f);
    ASSERT_EQ(x.actionUnits.size(), y.actionUnits.size());
    EXPECT_EQ(x.actionUnits[0].value, y.actionUnits[0].value) << t;
    EXPECT_EQ(x.parasympathetic, y.parasympathetic) << t;
    EXPECT_EQ(x.effectors[1], y.effectors[1]) << t;
    EXPECT_EQ(x.headRoll, y.headRoll) << t;
    EXPECT_EQ(x.gaze->target, y.gaze->target);
    if (x.gaze->position) {
      EXPECT_EQ(x.gaze->position->y, y.gaze->position->y) << t;
    }
  }
  // Writing what was read gives the same text.
  EXPECT_EQ(write_clip(back), text);
}

TEST(ClipLibrary, EveryShippedClipLoadsWithoutIssues) {
  const ClipLibrary library = ClipLibrary::with_builtin();
  for (const auto& issue : library.issues()) ADD_FAILURE() << issue.to_string();
  EXPECT_EQ(library.names(),
            (std::vector<std::string>{"embarrassed", "nod_smile", "surprised_look"}));
  const Clip* nod = library.find("nod_smile");
  ASSERT_NE(nod, nullptr);
  const ClipSample dip = nod->sample(0.25);
  ASSERT_TRUE(dip.headPitch.has_value());
  EXPECT_NEAR(*dip.headPitch, -8.0 * std::numbers::pi / 180.0, 1e-6);  // exactly at a key
  const Clip* surprise = library.find("Surprised_Look");
  ASSERT_NE(surprise, nullptr);
  EXPECT_GT(surprise->sample(0.25).actionUnits.at(0).value, 0.7f);
}

TEST(ClipLibrary, UnknownOrBrokenClipGivesAReason) {
  TempDir dir("clips");
  dir.write("wink.json", "{\"format\": \"vagus-clip\", \"version\": 1,\n"
                         "\"tracks\": [{\"type\": \"au\", \"au\": 46, \"side\": \"LEFT\",\n"
                         "  \"keys\": [{\"time\": 0, \"value\": 0}, {\"time\": 0.2, \"value\": 1}]}]}");
  dir.write("blink.json", "{\"format\": \"vagus-clip\", \"version\": 1,\n"
                          "\"tracks\": [{\"type\": \"au\", \"au\": 45,\n"
                          "  \"keys\": [{\"time\": 0.3, \"value\": 0}, {\"time\": 0.2, \"value\": 1}]}]}");
  ClipLibrary library = ClipLibrary::with_builtin();
  EXPECT_EQ(library.add_directory(dir.path()), 1u);
  EXPECT_NE(library.find("wink"), nullptr);  // the name defaults to the file's stem
  std::string reason;
  EXPECT_EQ(library.find("blink", &reason), nullptr);
  EXPECT_NE(reason.find("blink.json:3"), std::string::npos) << reason;
  EXPECT_NE(reason.find("/tracks/0/keys/1/time"), std::string::npos) << reason;
  EXPECT_EQ(library.find("moonwalk", &reason), nullptr);
  EXPECT_NE(reason.find("no clip named \"moonwalk\""), std::string::npos) << reason;
  EXPECT_NE(reason.find("nod_smile"), std::string::npos) << reason;
}

TEST(ClipLibrary, LaterDirectoryWins) {
  TempDir dir("override_clips");
  dir.write("nod.json", "{\"format\": \"vagus-clip\", \"version\": 1, \"name\": \"nod_smile\",\n"
                        "\"tracks\": [{\"type\": \"tone\", \"tone\": \"sympathetic\",\n"
                        "  \"keys\": [{\"time\": 0, \"value\": 42}]}]}");
  ClipLibrary library = ClipLibrary::with_builtin();
  library.add_directory(dir.path());
  const Clip* nod = library.find("nod_smile");
  ASSERT_NE(nod, nullptr);
  EXPECT_EQ(nod->sample(0.0).sympathetic, 42.0f);
  EXPECT_FALSE(nod->sample(0.0).headPitch.has_value());
}

struct BadClip {
  const char* body;  // inside {"format": "vagus-clip", "version": 1, ... }
  int line;          // counting the header line as line 1
  const char* field;
  const char* message;
};

class BadClipFile : public testing::TestWithParam<BadClip> {};

TEST_P(BadClipFile, ReportsFieldAndLine) {
  const BadClip& bad = GetParam();
  const std::string text = std::string("{\"format\": \"vagus-clip\", \"version\": 1,\n") + bad.body + "}";
  const ClipReadResult r = read_clip(text, "bad.json");
  EXPECT_FALSE(r.clip.has_value());
  const DataIssue* error = nullptr;
  for (const auto& i : r.issues) {
    if (!i.warning) { error = &i; break; }
  }
  ASSERT_NE(error, nullptr);
  EXPECT_EQ(error->field, bad.field) << error->to_string();
  EXPECT_EQ(error->line, bad.line) << error->to_string();
  EXPECT_NE(error->message.find(bad.message), std::string::npos) << error->to_string();
}

INSTANTIATE_TEST_SUITE_P(
    Errors, BadClipFile,
    testing::Values(
        BadClip{"\"tracks\": [{\"type\": \"au\", \"au\": 4,\n \"keys\": [{\"time\": 0, \"value\": 1.5}]}]",
                3, "/tracks/0/keys/0/value", "outside 0 .. 1"},
        BadClip{"\"tracks\": [{\"type\": \"tone\", \"tone\": \"vagal\", \"keys\": [{\"time\": 0, \"value\": 1}]}]",
                2, "/tracks/0/tone", "not sympathetic or parasympathetic"},
        BadClip{"\"tracks\": [\n{\"type\": \"wiggle\", \"keys\": []}]", 3, "/tracks/0/type",
                "not au, tone, effector, head or eye"},
        BadClip{"\"tracks\": [{\"type\": \"au\", \"au\": 4, \"keys\": [\n {\"time\": 0, \"value\": 0,"
                " \"interpolation\": \"bezier\", \"out\": {\"dt\": -0.1, \"dv\": 0}},\n"
                " {\"time\": 1, \"value\": 1}]}]",
                3, "/tracks/0/keys/0/out/dt", "outside 0 .."},
        BadClip{"\"tracks\": [{\"type\": \"au\", \"au\": 4, \"interpolation\": \"smooth\",\n"
                " \"keys\": [{\"time\": 0, \"value\": 0}]}]",
                2, "/tracks/0/interpolation", "not step, linear or bezier"},
        BadClip{"\"tracks\": [{\"type\": \"head\", \"axis\": \"yaw\", \"keys\": []}]", 2,
                "/tracks/0/keys", "non-empty array"},
        BadClip{"\"tracks\": [{\"type\": \"effector\", \"effector\": \"blush\",\n"
                " \"keys\": [{\"time\": 0, \"value\": 0}]}]",
                2, "/tracks/0/effector", "not skinTone, pupil"},
        BadClip{"\"gaze\": [\n {\"time\": 0, \"target\": \"a\", \"position\": [0, 0, 1]}]", 3,
                "/gaze/0", "exactly one of"},
        BadClip{"\"gaze\": [{\"time\": 0,\n \"position\": [0, 1]}]", 3, "/gaze/0/position",
                "[x, y, z]"},
        BadClip{"\"gaze\": [{\"time\": 0, \"target\": \"a\", \"interpolation\": \"bezier\"}]", 2,
                "/gaze/0/interpolation", "not step or linear"},
        BadClip{"\"tracks\": {}", 2, "/tracks", "expected an array"}));

TEST(ClipFile, HeaderErrors) {
  auto first_error = [](const std::string& text) {
    const ClipReadResult r = read_clip(text, "h.json");
    EXPECT_FALSE(r.clip.has_value());
    return r.issues.empty() ? std::string() : r.issues[0].to_string();
  };
  EXPECT_EQ(first_error("{\"format\": \"vagus-clip\", \"version\": 3, \"tracks\": []}"),
            "h.json:1: /version: version 3 is not supported (this reader knows version 1 to 2)");
  EXPECT_EQ(first_error("{\"format\": \"vagus-clip\", \"version\": 1.5, \"tracks\": []}"),
            "h.json:1: /version: version 1.5 is not supported (this reader knows version 1 to 2)");
  EXPECT_EQ(first_error("{\"format\": \"vagus-clip\", \"version\": 1, \"tracks\": [\n"
                        "{\"type\": \"eye\", \"eye\": \"left\", \"axis\": \"yaw\", \"keys\": [{\"time\": 0, \"value\": 1}]}]}"),
            "h.json:2: /tracks/0/type: eye tracks need \"version\": 2");
  EXPECT_EQ(first_error("{\"version\": 1}"), "h.json:1: missing required field \"format\"");
  EXPECT_NE(first_error("{\"format\": \"vagus-clip\",\n\"version\": 1,\n\"tracks\": [}")
                .find("h.json:3: not valid JSON"),
            std::string::npos);
}

TEST(ClipFile, UnusedHandlesAndUnknownFieldsWarnButLoad) {
  const ClipReadResult r = read_clip(
      "{\"format\": \"vagus-clip\", \"version\": 1, \"speed\": 2,\n"
      "\"tracks\": [{\"type\": \"au\", \"au\": 4, \"keys\": [\n"
      " {\"time\": 0, \"value\": 0, \"out\": {\"dt\": 0.1, \"dv\": 0}},\n"
      " {\"time\": 1, \"value\": 1}]}]}",
      "w.json");
  ASSERT_TRUE(r.clip.has_value());
  ASSERT_EQ(r.issues.size(), 2u);
  EXPECT_TRUE(r.issues[0].warning && r.issues[1].warning);
  EXPECT_EQ(r.issues[0].field, "/speed");
  EXPECT_EQ(r.issues[1].field, "/tracks/0/keys/0/out");
  EXPECT_EQ(r.issues[1].line, 3);
  EXPECT_NE(r.issues[1].message.find("no Bezier segment"), std::string::npos);
}

}  // namespace
}  // namespace vagus

namespace vagus {
namespace {

TEST(ClipFile, IssuesPerFileAreCapped) {
  std::string text = "{\"format\": \"vagus-clip\", \"version\": 1, \"tracks\": [{\"type\": \"au\", "
                     "\"au\": 1, \"keys\": [";
  for (int i = 0; i < 500; ++i) {
    text += std::string(i ? "," : "") + "\n{\"time\": " + std::to_string(i) + ", \"value\": 7}";
  }
  text += "]}]}";
  const ClipReadResult r = read_clip(text, "many.json");
  EXPECT_FALSE(r.clip.has_value());
  ASSERT_EQ(r.issues.size(), kMaxIssuesPerFile + 1);
  EXPECT_EQ(r.issues.front().line, 2);
  EXPECT_NE(r.issues.back().message.find("not reported"), std::string::npos);
}

}  // namespace
}  // namespace vagus
