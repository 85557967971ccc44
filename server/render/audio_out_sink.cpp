#include "vagus/server/audio_out_sink.h"

#include <cstdio>

namespace vagus::server {
namespace {

void log(const std::string& line) { std::fprintf(stderr, "vagusd: %s\n", line.c_str()); }

}  // namespace

void AudioOutSink::speech(double time, const std::vector<SpeechAudio>& utterances) {
  out_.observe(time, utterances);
  if (!reported_) {
    reported_ = true;
    const media::AudioOutStats s = out_.stats();
    log(s.running ? "playing speech through " + out_.options().player
                  : "speech is not played: " + s.error);
  }
}

void AudioOutSink::stop() {
  out_.stop();
  const media::AudioOutStats s = out_.stats();
  if (!s.error.empty() && s.samplesWritten > 0) log("speech playback ended: " + s.error);
}

std::string AudioOutSink::status() const {
  return std::string(" audioOut=") + (out_.stats().running ? "1" : "0");
}

}  // namespace vagus::server
