// AudioTrack: the speech audio of a timeline, as the realizer scheduled it and as it was
// really heard (cut off where an utterance was interrupted or replaced).
//
//   vagus::media::AudioTrack track;
//   for (each realizer step at t) track.observe(t, realizer.speech_audio());
//   std::vector<std::int16_t> pcm = track.mix(t0, t1, track.sample_rate());
//
// The realizer lists the utterances that are scheduled or playing (Realizer::speech_audio());
// an utterance that vanishes from that list before its start + duration was interrupted at
// the time the list was observed without it, so its audio stops there at once. Observing
// repeatedly turns that into segments: start, PCM, end (the natural end or the cut-off).
// Pure data: no clock, no threads, no I/O. The same sequence of observations gives the same
// segments and the same mix, sample for sample.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "vagus/feedback.h"
#include "vagus/realizer.h"

namespace vagus::media {

// The rate used when a track has no utterance to take it from (espeak-ng's own rate).
inline constexpr int kDefaultAudioRate = 22050;
inline constexpr int kMinAudioRate = 8000;
inline constexpr int kMaxAudioRate = 192000;
// Longest mix(), so that one request cannot ask for unbounded memory (1 hour; 159 MB of
// PCM16 at 22.05 kHz, 691 MB at 96 kHz).
inline constexpr double kMaxMixSeconds = 3600.0;

struct AudioSegment {
  ClientId client = 0;
  std::string block, behaviour;
  double start = 0.0;  // realizer time of the first sample
  double end = 0.0;    // realizer time after the last audible sample: start + duration, or
                       // the cut-off (never before start: an utterance removed before it began
                       // is a silent segment with end == start)
  bool interrupted = false;  // end is a cut-off, not the natural end
  bool open = true;          // still listed at the last observation (end may still move)
  std::shared_ptr<const speech::SpeechUtterance> utterance;

  double natural_end() const;  // start + the utterance's duration
};

class AudioTrack {
 public:
  // Takes the utterances listed at realizer time `time` (non-decreasing from one call to the
  // next; an earlier time is treated as the latest one seen). A listed utterance not yet known
  // becomes a segment; a known open one not listed any more is closed: cut at `time` when
  // that is before its natural end.
  void observe(double time, const std::vector<SpeechAudio>& utterances);

  // Closes every open segment as if the list were empty at `time` (end of a recording).
  void close_all(double time);

  // Segments by start time (stable: equal starts keep their order of appearance).
  const std::vector<AudioSegment>& segments() const { return segments_; }
  bool empty() const { return segments_.empty(); }
  double last_observation() const { return lastTime_; }

  // Drops closed segments that ended before `time` (a long-running recorder keeps only what it
  // may still mix). Open segments are kept.
  void forget_before(double time);
  void clear();

  // The highest sample rate among the segments, kDefaultAudioRate when there are none: the
  // rate at which mix() reproduces every utterance sample for sample.
  int sample_rate() const;

  // Mono PCM16 of realizer time [t0, t1) at `sampleRate` (clamped to kMinAudioRate ..
  // kMaxAudioRate): round((t1 - t0) * rate) samples, sample n at t0 + n / rate. Overlapping
  // segments are summed and clipped to the PCM16 range; silence where nothing plays; open
  // segments play to their natural end. An utterance at the mix rate is copied sample for
  // sample from the first output sample at or after its start (so it is placed at most one
  // sample, 45 us at 22.05 kHz, late);
  // another rate is resampled by linear interpolation (adequate for speech previews; mix at
  // sample_rate() and let the encoder resample for anything else). Empty when t1 <= t0;
  // t1 - t0 is limited to kMaxMixSeconds.
  std::vector<std::int16_t> mix(double t0, double t1, int sampleRate) const;

  // Adds segments into `out` (int32 accumulators of out.size() samples from t0, unclipped);
  // mix() is this plus clipping. For callers that mix in blocks.
  void accumulate(double t0, int sampleRate, std::vector<std::int32_t>& out) const;

 private:
  std::vector<AudioSegment> segments_;
  double lastTime_ = 0.0;
  bool observed_ = false;
};

// Same segments, any number of observations: the utterance identity used by observe().
bool same_utterance(const AudioSegment& segment, const SpeechAudio& audio);

// Clips int32 accumulators to PCM16.
std::vector<std::int16_t> clip_to_pcm16(const std::vector<std::int32_t>& accumulators);

}  // namespace vagus::media
