// SpeechStreamSink: the speech audio as it is heard, in timestamped PCM chunks for live
// listeners (vagusd publishes them on /stream.audio and /ws?audio=1, docs/HTTP.md).
//
//   auto speech = std::make_shared<vagus::server::SpeechStreamSink>(
//       [&](const vagus::server::SpeechChunk& c) { http.publish_audio(...); });
//   daemon.add_tick_sink(speech);
//
// A TickSink that wants_speech(): it follows Realizer::speech_audio() in a media::AudioTrack
// and, at every tick, hands out the audio of the realizer time since the last tick, so a
// chunk never carries audio that an interruption could still cut (interrupted speech stops
// in the stream at the cut, like the mouth). Silence is not sent: a listener places each
// chunk by its start time. Clock thread; the callback must be quick.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "vagus/media/audio_track.h"
#include "vagus/server/daemon.h"

namespace vagus::server {

// Longest chunk: a tick that comes late (a busy machine, a long virtual advance) is split.
inline constexpr double kMaxSpeechChunkSeconds = 1.0;

struct SpeechChunk {
  int sampleRate = 0;
  double start = 0.0;  // realizer time of the first sample
  std::vector<std::int16_t> samples;  // mono PCM16
};

class SpeechStreamSink : public TickSink {
 public:
  using Callback = std::function<void(const SpeechChunk&)>;
  explicit SpeechStreamSink(Callback callback) : callback_(std::move(callback)) {}

  bool wants_speech() const override { return true; }
  void speech(double time, const std::vector<SpeechAudio>& utterances) override;
  void tick(double time, const FaceState& state) override;
  void shutting_down(double time, const FaceState& state) override;

  std::uint64_t chunks() const { return chunks_; }

 private:
  void flush_to(double time);

  Callback callback_;
  media::AudioTrack track_;
  double sent_ = 0.0;  // audio before this realizer time has been handed out
  bool started_ = false;
  std::uint64_t chunks_ = 0;
};

}  // namespace vagus::server
