// The oculomotor system behind the Realizer: BML gaze and head behaviours, scheduled by the
// timeline, arrive in FaceState at the times the feedback announces.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include "oculomotor_test_util.h"
#include "vagus/realizer.h"

namespace vagus {
namespace {

// Two identical runs (same BML, same seed): the first at 60 fps learns the sync times from the
// feedback, the second samples every millisecond around them (a Realizer tick carries the
// whole physiology and is too slow to run at 1 kHz for seconds).
struct Performance {
  std::map<std::string, double> syncs;
  std::vector<double> times;
  std::vector<FaceState> states;
};

Performance perform(const std::vector<double>& fineAround) {
  Realizer realizer(RealizerOptions{.seed = 3});
  realizer.perform(R"(<bml xmlns="http://www.bml-initiative.org/bml/bml-1.0" id="b1">
      <gaze id="g1" target="camera"/>
      <head id="h1" lexeme="NOD" repetition="2" amount="1" start="0.5"/>
    </bml>)",
                   1, 0.0);
  Performance run;
  double t = 0.0;
  while (t < 2.5) {
    realizer.step(t);
    for (auto& ev : realizer.take_feedback())
      if (auto* s = std::get_if<SyncPointProgress>(&ev.feedback)) run.syncs[s->id] = s->globalTime;
    run.times.push_back(t);
    run.states.push_back(realizer.state());
    bool fine = false;
    for (double f : fineAround) fine = fine || std::fabs(t - f) < 0.015;
    t += fine ? 0.001 : 1.0 / 60.0;
  }
  return run;
}

TEST(RealizerChain, HeadStrokesAndGazeReadyMatchTheirFeedback) {
  const Performance coarse = perform({});
  for (const char* id : {"b1:h1:stroke", "b1:h1:stroke:2", "b1:g1:ready"})
    ASSERT_TRUE(coarse.syncs.count(id)) << id;
  const Performance run = perform({coarse.syncs.at("b1:h1:stroke"), coarse.syncs.at("b1:h1:stroke:2"),
                           coarse.syncs.at("b1:g1:ready")});
  EXPECT_EQ(run.syncs, coarse.syncs) << "the timeline does not depend on the tick";
  auto nearest = [&](double t) {
    std::size_t best = 0;
    for (std::size_t i = 0; i < run.times.size(); ++i)
      if (std::fabs(run.times[i] - t) < std::fabs(run.times[best] - t)) best = i;
    return best;
  };
  for (const char* id : {"b1:h1:stroke", "b1:h1:stroke:2"}) {
    const double at = run.syncs.at(id);
    // The head is at its lowest within 2 ms of the stroke feedback.
    double lowest = 1e9, lowestAt = 0.0;
    for (std::size_t i = 0; i < run.times.size(); ++i)
      if (std::fabs(run.times[i] - at) < 0.0145 && run.states[i].head.pitch < lowest)
        lowest = run.states[i].head.pitch, lowestAt = run.times[i];
    EXPECT_NEAR(lowestAt, at, 0.002) << id;
    EXPECT_LT(lowest, -15.0 * test::kDeg) << id;
  }
  const FaceState& ready = run.states[nearest(run.syncs.at("b1:g1:ready"))];
  const OculomotorOptions geometry;  // the Realizer's default eye geometry
  EXPECT_LT(test::gaze_error_deg(ready, geometry, ready.gazeTarget), 1.5);
  EXPECT_NEAR(ready.gazeTarget.z, 0.6f, 0.05f) << "the camera target";
}

// The Realizer aims the eyes from the character's eye centres when it is given them: a target at
// the height of those centres needs no pitch, while the default geometry (eyes at y = 0) would
// look up to it.
TEST(RealizerChain, EyesAimFromTheCharactersEyeCentres) {
  const char* bml =
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" xmlns:vg=\"urn:vagus:bml:1.0\""
      " id=\"b1\"><vg:target id=\"p\" position=\"0 0.1 0.4\"/>"
      "<gaze id=\"g1\" target=\"p\" start=\"0\" end=\"3\"/></bml>";
  auto pitch_at_2s = [&](bool characterEyes) {
    RealizerOptions o;
    o.synthesizeSpeech = false;
    if (characterEyes) {
      o.leftEyeCentre = Vec3f{0.032f, 0.1f, 0.0f};
      o.rightEyeCentre = Vec3f{-0.032f, 0.1f, 0.0f};
    }
    Realizer r(o);
    r.perform(bml, 1, 0.0);
    for (int i = 0; i <= 120; ++i) r.step(i / 60.0);
    const FaceState& s = r.state();
    return 0.5f * (s.leftEye.pitch + s.rightEye.pitch);
  };
  EXPECT_LT(std::fabs(pitch_at_2s(true)), 2.0f * float(test::kDeg));
  EXPECT_GT(pitch_at_2s(false), 8.0f * float(test::kDeg));
}

}  // namespace
}  // namespace vagus
