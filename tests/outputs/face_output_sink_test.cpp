// FaceOutputSink: the clock thread only copies into a bounded queue; the worker maps, encodes
// and sends; a full queue drops the oldest frames and counts them; a failing output is counted
// and nothing stops.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include "vagus/outputs/face_output_sink.h"

using namespace vagus;
using namespace vagus::outputs;

namespace {

// Records the frame times it sends; blocks while `hold` is set; throws on the frames `fails` picks.
class Recorder : public FaceOutput {
 public:
  struct Shared {
    std::mutex m;
    std::condition_variable cv;
    bool hold = false;
    std::vector<double> times;
    std::vector<float> jaw;
  };
  Recorder(std::shared_ptr<Shared> s, double fps = 0.0, int throwEvery = 0)
      : s_(std::move(s)), fps_(fps), throwEvery_(throwEvery) {}
  std::string name() const override { return "recorder"; }
  std::string destination() const override { return "memory"; }
  double fps() const override { return fps_; }
  bool send(double time, const FaceChannels& c) override {
    std::unique_lock lock(s_->m);
    s_->cv.wait(lock, [&] { return !s_->hold; });
    if (throwEvery_ > 0 && ++calls_ % throwEvery_ == 0) throw std::runtime_error("receiver gone");
    s_->times.push_back(time);
    s_->jaw.push_back(c.arkit[17]);
    return true;
  }

 private:
  std::shared_ptr<Shared> s_;
  double fps_;
  int throwEvery_;
  int calls_ = 0;
};

std::vector<std::unique_ptr<FaceOutput>> one(std::unique_ptr<FaceOutput> o) {
  std::vector<std::unique_ptr<FaceOutput>> v;
  v.push_back(std::move(o));
  return v;
}

void release(Recorder::Shared& s) {
  {
    std::lock_guard lock(s.m);
    s.hold = false;
  }
  s.cv.notify_all();
}

}  // namespace

TEST(FaceOutput, TheWorkerMapsEveryStateThroughTheArkitMapping) {
  auto shared = std::make_shared<Recorder::Shared>();
  FaceOutputSink sink(one(std::make_unique<Recorder>(shared)));
  ASSERT_EQ(sink.mapping_error(), "");
  sink.start();
  FaceState s;
  s.actionUnits.set(26, Side::Both, 1.0f);
  sink.tick(0.5, s);
  sink.stop();
  ASSERT_EQ(shared->times.size(), 1u);
  EXPECT_EQ(shared->times[0], 0.5);
  EXPECT_NEAR(shared->jaw[0], FaceChannelMapper().map(s).arkit[17], 1e-6f);
  EXPECT_GT(shared->jaw[0], 0.3f) << "AU26 opens the jaw";
  EXPECT_EQ(sink.stats().outputs.at(0).sent, 1u);
}

TEST(FaceOutput, AStalledReceiverNeverDelaysTheClockAndTheOldestFramesAreDropped) {
  auto shared = std::make_shared<Recorder::Shared>();
  shared->hold = true;
  constexpr std::size_t kQueue = 4;
  FaceOutputSink sink(one(std::make_unique<Recorder>(shared)), kQueue);
  sink.start();
  FaceState s;
  s.sweatTear.width = s.sweatTear.height = 512;
  s.sweatTear.rg.assign(512 * 512 * 2, 7);  // a texture the clock thread must not copy
  constexpr int kTicks = 600;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < kTicks; ++i) sink.tick(i / 60.0, s);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // 600 copies of a state without its texture: far below a millisecond each, although the
  // receiver has taken nothing at all.
  EXPECT_LT(ms / kTicks, 0.5) << ms << " ms for " << kTicks << " ticks";
  release(*shared);
  sink.stop();
  const auto st = sink.stats();
  EXPECT_EQ(st.frames, static_cast<std::uint64_t>(kTicks));
  EXPECT_EQ(st.dropped + st.outputs.at(0).sent, st.frames);
  EXPECT_GE(st.dropped, kTicks - kQueue - 1);
  ASSERT_GE(shared->times.size(), kQueue);
  // The newest frames survive: the last kQueue sent are the last kQueue ticked.
  for (std::size_t i = 0; i < kQueue; ++i)
    EXPECT_DOUBLE_EQ(shared->times[shared->times.size() - kQueue + i],
                     (kTicks - kQueue + i) / 60.0);
}

TEST(FaceOutput, AThrowingOutputIsCountedAndTheOthersGoOn) {
  auto a = std::make_shared<Recorder::Shared>();
  auto b = std::make_shared<Recorder::Shared>();
  std::vector<std::unique_ptr<FaceOutput>> outs;
  outs.push_back(std::make_unique<Recorder>(a, 0.0, 2));  // every second send throws
  outs.push_back(std::make_unique<Recorder>(b));
  FaceOutputSink sink(std::move(outs), 64);
  sink.start();
  FaceState s;
  for (int i = 0; i < 10; ++i) sink.tick(i / 60.0, s);
  sink.stop();
  const auto st = sink.stats();
  EXPECT_EQ(st.outputs[0].sent, 5u);
  EXPECT_EQ(st.outputs[0].sendErrors, 5u);
  EXPECT_EQ(st.outputs[1].sent, 10u);
  EXPECT_EQ(st.errors, 0u);
  EXPECT_EQ(b->times.size(), 10u);
}

TEST(FaceOutput, AnOutputWithItsOwnRateSendsBelowTheTickRate) {
  auto shared = std::make_shared<Recorder::Shared>();
  FaceOutputSink sink(one(std::make_unique<Recorder>(shared, 30.0)), 128);
  sink.start();
  FaceState s;
  for (int i = 0; i < 60; ++i) sink.tick(i / 60.0, s);
  sink.stop();
  ASSERT_EQ(shared->times.size(), 30u);
  EXPECT_DOUBLE_EQ(shared->times[1], 2 / 60.0);
  EXPECT_NE(sink.status().find(" recorderSent=30"), std::string::npos) << sink.status();
  EXPECT_NE(sink.status().find(" faceFramesDropped=0"), std::string::npos) << sink.status();
}
