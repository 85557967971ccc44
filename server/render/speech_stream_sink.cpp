#include "vagus/server/speech_stream_sink.h"

#include <algorithm>
#include <cmath>

namespace vagus::server {

void SpeechStreamSink::speech(double time, const std::vector<SpeechAudio>& utterances) {
  track_.observe(time, utterances);
}

void SpeechStreamSink::tick(double time, const FaceState& /*state*/) { flush_to(time); }

void SpeechStreamSink::shutting_down(double time, const FaceState& /*state*/) {
  // end_all comes next: what was heard up to now is the last audio.
  flush_to(time);
}

void SpeechStreamSink::flush_to(double time) {
  if (!started_) {
    started_ = true;
    sent_ = time;
    return;
  }
  if (!(time > sent_)) return;
  const int rate = track_.sample_rate();
  // Sample-aligned boundaries: consecutive chunks join without a gap or an overlap.
  auto sample_index = [rate](double t) { return std::llround(t * rate); };
  while (sample_index(time) > sample_index(sent_)) {
    double t0 = sent_;
    double t1 = std::min(time, t0 + kMaxSpeechChunkSeconds);
    const long long n0 = sample_index(t0), n1 = sample_index(t1);
    const double a = static_cast<double>(n0) / rate, b = static_cast<double>(n1) / rate;
    bool audible = false;
    for (const auto& s : track_.segments())
      audible |= s.end > a && s.start < b && s.end > s.start;
    if (audible) {
      SpeechChunk chunk;
      chunk.sampleRate = rate;
      chunk.start = a;
      chunk.samples = track_.mix(a, b, rate);
      if (std::any_of(chunk.samples.begin(), chunk.samples.end(),
                      [](std::int16_t v) { return v != 0; })) {
        ++chunks_;
        if (callback_) callback_(chunk);
      }
    }
    sent_ = t1;
  }
  track_.forget_before(sent_);
}

}  // namespace vagus::server
