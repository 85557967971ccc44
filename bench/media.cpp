// Media: what recording costs the threads that carry feedback and frames, and how fast
// ffmpeg takes frames.
//   BM_AudioTrackObserve   clock thread: one RecordSink::speech() worth of bookkeeping
//   BM_AudioTrackMix       encoder thread at stop: mixing a minute of speech
//   BM_VideoWriterEncode   frames per second through the pipe into libx264 (640x480)
//   BM_FrameCopy           one 640x480 frame copied, warm and after a 30 fps pause (the floor
//                          of the next one)
//   BM_RecordSinkOnFrame   render thread: handing one 640x480 frame to the recorder
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "vagus/media/audio_track.h"
#include "vagus/media/video_writer.h"
#include "vagus/renderer.h"
#include "vagus/server/record_sink.h"
#include "vagus/speech.h"

namespace {

namespace fs = std::filesystem;

std::shared_ptr<const vagus::speech::SpeechUtterance> tone(double seconds, double hz) {
  auto u = std::make_shared<vagus::speech::SpeechUtterance>();
  u->sampleRate = 22050;
  u->samples.resize(static_cast<std::size_t>(seconds * 22050));
  for (std::size_t i = 0; i < u->samples.size(); ++i)
    u->samples[i] = static_cast<std::int16_t>(6000 * std::sin(2 * M_PI * hz * static_cast<double>(i) / 22050));
  u->duration = seconds;
  return u;
}

std::vector<vagus::SpeechAudio> utterances(int count, double spacing) {
  std::vector<vagus::SpeechAudio> list;
  for (int i = 0; i < count; ++i) {
    vagus::SpeechAudio a;
    a.client = 1;
    a.block = "b" + std::to_string(i);
    a.behaviour = "s1";
    a.start = i * spacing;
    a.utterance = tone(3.0, 180.0 + 20 * i);
    list.push_back(std::move(a));
  }
  return list;
}

fs::path scratch() {
  fs::path dir = fs::temp_directory_path() / ("vagus-bench-media-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  return dir;
}

// A frame with a moving gradient, so that the encoder has motion to code (a rendered face
// moves less and compresses better: the figure is a conservative one).
void fill_frame(std::vector<std::uint8_t>& rgba, int w, int h, int k) {
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      std::uint8_t* p = &rgba[(static_cast<std::size_t>(y) * w + x) * 4];
      p[0] = static_cast<std::uint8_t>(x + k * 3);
      p[1] = static_cast<std::uint8_t>(y + k);
      p[2] = static_cast<std::uint8_t>((x ^ y) + k * 2);
      p[3] = 255;
    }
}

void BM_AudioTrackObserve(benchmark::State& state) {
  const auto list = utterances(static_cast<int>(state.range(0)), 1.0);
  vagus::media::AudioTrack track;
  double t = 0.0;
  for (auto _ : state) {
    track.observe(t, list);
    t += 1.0 / 60.0;
    benchmark::DoNotOptimize(track.segments().data());
  }
  state.SetLabel(std::to_string(state.range(0)) + " utterances listed");
}
BENCHMARK(BM_AudioTrackObserve)->Arg(1)->Arg(4)->Arg(16);

void BM_AudioTrackMix(benchmark::State& state) {
  vagus::media::AudioTrack track;
  track.observe(0.0, utterances(20, 3.0));  // 20 utterances of 3 s back to back: a minute
  for (auto _ : state) {
    auto pcm = track.mix(0.0, 60.0, 22050);
    benchmark::DoNotOptimize(pcm.data());
  }
  state.counters["audio_s_per_s"] = benchmark::Counter(60.0, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_AudioTrackMix)->Unit(benchmark::kMillisecond);

void BM_VideoWriterEncode(benchmark::State& state) {
  const int w = 640, h = 480;
  const char* preset = state.range(0) == 0 ? "veryfast" : "medium";
  const fs::path dir = scratch();
  vagus::media::VideoWriter writer;
  vagus::media::VideoOptions o;
  o.width = w;
  o.height = h;
  o.fps = 30.0;
  o.crf = vagus::server::kDefaultRecordCrf;
  o.preset = preset;
  if (vagus::Status opened = writer.open(dir / "encode.mp4", o); !opened.ok()) {
    state.SkipWithError(opened.message().c_str());
    return;
  }
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
  int k = 0;
  const auto begin = std::chrono::steady_clock::now();
  for (auto _ : state) {
    state.PauseTiming();
    fill_frame(rgba, w, h, k);
    state.ResumeTiming();
    writer.add_frame(rgba.data(), rgba.size(), k / 30.0);
    ++k;
  }
  // The frames still inside ffmpeg count too: the time to finish is part of the work.
  const auto beforeFinish = std::chrono::steady_clock::now();
  const auto r = writer.finish();
  const auto end = std::chrono::steady_clock::now();
  if (!r.ok) state.SkipWithError(r.error.c_str());
  // Wall clock, finish() included: the encoder's own throughput (ffmpeg is another process,
  // so this process's CPU time says nothing).
  state.counters["encoded_fps"] = k / std::chrono::duration<double>(end - begin).count();
  state.counters["finish_ms"] =
      std::chrono::duration<double, std::milli>(end - beforeFinish).count();
  state.SetLabel(std::string("libx264 ") + preset + ", 640x480, wall clock");
  fs::remove_all(dir);
}
BENCHMARK(BM_VideoWriterEncode)->Arg(0)->Arg(1)->Iterations(150)->UseRealTime()->Unit(benchmark::kMillisecond);

// The floor under BM_RecordSinkOnFrame: one 640x480 RGBA copy into a reused buffer.
// Arg 1: with the same 33 ms pause between copies as BM_RecordSinkOnFrame (cold caches).
void BM_FrameCopy(benchmark::State& state) {
  std::vector<std::uint8_t> from(640u * 480u * 4u, 7), to(from.size());
  for (auto _ : state) {
    to.assign(from.begin(), from.end());
    benchmark::DoNotOptimize(to.data());
    if (state.range(0)) {
      state.PauseTiming();
      usleep(33333);
      state.ResumeTiming();
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(from.size()));
}
BENCHMARK(BM_FrameCopy)->Arg(0)->UseRealTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FrameCopy)->Arg(1)->Iterations(120)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_RecordSinkOnFrame(benchmark::State& state) {
  const fs::path dir = scratch();
  vagus::server::RecordOptions o;
  o.outputDir = dir.string();
  o.audio = false;
  auto sink = std::make_shared<vagus::server::RecordSink>(o);
  sink->start();
  vagus::FaceState face;
  sink->instruction(1, "tcp:1", "record", "start onframe.mp4", 0.0, face);
  vagus::Image frame;
  frame.width = o.width;
  frame.height = o.height;
  frame.rgba.resize(static_cast<std::size_t>(o.width) * o.height * 4);
  fill_frame(frame.rgba, o.width, o.height, 0);
  int k = 0;
  for (auto _ : state) {
    sink->on_frame(frame, k / 30.0);
    ++k;
    state.PauseTiming();
    usleep(33333);  // the renderer's 30 fps
    state.ResumeTiming();
  }
  sink->instruction(1, "tcp:1", "record", "stop", k / 30.0, face);
  sink->stop();
  const auto s = sink->stats();
  state.counters["dropped"] = static_cast<double>(s.framesDropped);
  state.counters["recorded"] = static_cast<double>(s.frames);
  state.SetLabel("640x480 at 30 fps, queue " + std::to_string(o.maxQueuedFrames));
  fs::remove_all(dir);
}
BENCHMARK(BM_RecordSinkOnFrame)->Iterations(120)->UseRealTime()->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
