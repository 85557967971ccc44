// AudioOutSink: vagusd's speech on the sound device (--audio-out), a TickSink.
#pragma once

#include <string>
#include <vector>

#include "vagus/media/audio_out.h"
#include "vagus/server/daemon.h"

namespace vagus::server {

// AudioOutSink: plays the speech on the sound device while vagusd runs in real time
// (vagus/media/audio_out.h; aplay by default). Optional: when the player cannot start, that is
// logged once and everything else goes on. status() adds " audioOut=0|1".
class AudioOutSink : public TickSink {
 public:
  explicit AudioOutSink(media::AudioOutOptions options) : out_(std::move(options)) {}
  void tick(double /*time*/, const FaceState& /*state*/) override {}
  bool wants_speech() const override { return true; }
  void speech(double time, const std::vector<SpeechAudio>& utterances) override;
  void stop() override;
  std::string status() const override;
  media::AudioOutStats stats() const { return out_.stats(); }

 private:
  media::AudioOut out_;
  bool reported_ = false;  // clock thread: the start failure was logged
};

}  // namespace vagus::server
