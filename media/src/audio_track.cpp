#include "vagus/media/audio_track.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "vagus/speech.h"

namespace vagus::media {
namespace {

double duration_of(const speech::SpeechUtterance* u) {
  if (!u || u->sampleRate <= 0) return 0.0;
  return static_cast<double>(u->samples.size()) / u->sampleRate;
}

int clamp_rate(int rate) { return std::clamp(rate, kMinAudioRate, kMaxAudioRate); }

}  // namespace

double AudioSegment::natural_end() const { return start + duration_of(utterance.get()); }

bool same_utterance(const AudioSegment& segment, const SpeechAudio& audio) {
  // The synthesiser's cache may hand the same utterance to a later block with the same ids,
  // so the start time is part of the identity (the scheduler fixes it when the block is
  // scheduled and never moves it).
  return segment.utterance == audio.utterance && segment.start == audio.start &&
         segment.client == audio.client && segment.block == audio.block &&
         segment.behaviour == audio.behaviour;
}

void AudioTrack::observe(double time, const std::vector<SpeechAudio>& utterances) {
  if (observed_ && time < lastTime_) time = lastTime_;
  observed_ = true;
  lastTime_ = time;

  std::vector<bool> seen(segments_.size(), false);
  std::vector<const SpeechAudio*> fresh;
  for (const SpeechAudio& a : utterances) {
    if (!a.utterance) continue;
    bool known = false;
    for (std::size_t i = 0; i < segments_.size(); ++i) {
      if (segments_[i].open && !seen[i] && same_utterance(segments_[i], a)) {
        seen[i] = true;
        known = true;
        break;
      }
    }
    if (!known) fresh.push_back(&a);
  }
  std::vector<bool> unheard(segments_.size(), false);
  for (std::size_t i = 0; i < segments_.size(); ++i) {
    AudioSegment& s = segments_[i];
    if (!s.open || seen[i]) continue;
    s.open = false;
    const double natural = s.natural_end();
    if (time < natural) {
      s.end = std::max(time, s.start);
      s.interrupted = true;
    } else {
      s.end = natural;
    }
    // Cut before it began: never heard, so its audio goes now. Kept, a speech scheduled far
    // ahead (behind an endless block) would hold its PCM until its start time.
    unheard[i] = s.end <= s.start;
  }
  std::size_t k = 0;
  std::erase_if(segments_, [&](const AudioSegment&) { return unheard[k++]; });
  for (const SpeechAudio* a : fresh) {
    AudioSegment s;
    s.client = a->client;
    s.block = a->block;
    s.behaviour = a->behaviour;
    s.start = a->start;
    s.utterance = a->utterance;
    s.end = s.natural_end();
    // Listed for the first time after it should already have stopped playing: the list
    // is what plays, so it still plays; nothing is known about a cut-off yet.
    auto at = std::upper_bound(segments_.begin(), segments_.end(), s.start,
                               [](double t, const AudioSegment& x) { return t < x.start; });
    segments_.insert(at, std::move(s));
  }
}

void AudioTrack::close_all(double time) { observe(time, {}); }

void AudioTrack::forget_before(double time) {
  std::erase_if(segments_, [time](const AudioSegment& s) { return !s.open && s.end < time; });
}

void AudioTrack::clear() {
  segments_.clear();
  observed_ = false;
  lastTime_ = 0.0;
}

int AudioTrack::sample_rate() const {
  int rate = 0;
  for (const auto& s : segments_)
    if (s.utterance) rate = std::max(rate, s.utterance->sampleRate);
  return rate > 0 ? clamp_rate(rate) : kDefaultAudioRate;
}

void AudioTrack::accumulate(double t0, int sampleRate, std::vector<std::int32_t>& out) const {
  const int rate = clamp_rate(sampleRate);
  const auto count = static_cast<std::int64_t>(out.size());
  if (count == 0) return;
  for (const AudioSegment& s : segments_) {
    const speech::SpeechUtterance* u = s.utterance.get();
    if (!u || u->sampleRate <= 0 || u->samples.empty()) continue;
    const double end = std::min(s.end, s.natural_end());
    if (!(end > s.start)) continue;
    // Output samples n with t0 + n/rate in [start, end). gridStart: the first output sample
    // at or after the segment's start (may be negative when it began before t0).
    const auto gridStart = static_cast<std::int64_t>(std::ceil((s.start - t0) * rate - 1e-9));
    const auto first = std::max<std::int64_t>(0, gridStart);
    const auto last = std::min<std::int64_t>(
        count, static_cast<std::int64_t>(std::ceil((end - t0) * rate - 1e-9)));
    if (first >= last) continue;
    const auto& pcm = u->samples;
    const auto size = static_cast<std::int64_t>(pcm.size());
    const double ratio = static_cast<double>(u->sampleRate) / rate;
    // Source position of output sample n: (t0 + n/rate - start) * srcRate.
    const double base = (t0 - s.start) * u->sampleRate;
    if (u->sampleRate == rate) {
      // The utterance's first sample on the first grid sample: every sample once, unaltered.
      for (std::int64_t n = first; n < last; ++n) {
        const std::int64_t k = n - gridStart;
        if (k >= 0 && k < size) out[static_cast<std::size_t>(n)] += pcm[static_cast<std::size_t>(k)];
      }
    } else {
      for (std::int64_t n = first; n < last; ++n) {
        const double p = base + static_cast<double>(n) * ratio;
        if (p < 0.0) continue;
        const auto k = static_cast<std::int64_t>(p);
        if (k >= size) break;
        const double frac = p - static_cast<double>(k);
        const double a = pcm[static_cast<std::size_t>(k)];
        const double b = k + 1 < size ? pcm[static_cast<std::size_t>(k + 1)] : 0.0;
        out[static_cast<std::size_t>(n)] += static_cast<std::int32_t>(std::lround(a + (b - a) * frac));
      }
    }
  }
}

std::vector<std::int16_t> clip_to_pcm16(const std::vector<std::int32_t>& accumulators) {
  std::vector<std::int16_t> out(accumulators.size());
  for (std::size_t i = 0; i < accumulators.size(); ++i)
    out[i] = static_cast<std::int16_t>(std::clamp<std::int32_t>(
        accumulators[i], std::numeric_limits<std::int16_t>::min(),
        std::numeric_limits<std::int16_t>::max()));
  return out;
}

std::vector<std::int16_t> AudioTrack::mix(double t0, double t1, int sampleRate) const {
  if (!(t1 > t0) || !std::isfinite(t0) || !std::isfinite(t1)) return {};
  const int rate = clamp_rate(sampleRate);
  const double seconds = std::min(t1 - t0, kMaxMixSeconds);
  std::vector<std::int32_t> acc(static_cast<std::size_t>(std::llround(seconds * rate)), 0);
  accumulate(t0, rate, acc);
  return clip_to_pcm16(acc);
}

}  // namespace vagus::media
