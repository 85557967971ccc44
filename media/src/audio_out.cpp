#include "vagus/media/audio_out.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <bit>
#include <cerrno>
#include <cmath>
#include <exception>

#include "process.h"

namespace vagus::media {

AudioOut::AudioOut(AudioOutOptions options) : options_(std::move(options)) {
  options_.sampleRate = std::clamp(options_.sampleRate, kMinAudioRate, kMaxAudioRate);
  if (!(options_.lead > 0.0)) options_.lead = kDefaultAudioOutLead;
  options_.lead = std::min(options_.lead, kMaxAudioOutLead);
  if (!(options_.block > 0.0)) options_.block = kDefaultAudioOutBlock;
  options_.block = std::min(options_.block, options_.lead);
}

AudioOut::~AudioOut() { stop(); }

double AudioOut::now_locked() const {
  return anchorTime_ +
         std::chrono::duration<double>(std::chrono::steady_clock::now() - anchorWall_).count();
}

Status AudioOut::start(double time) {
  std::lock_guard lock(m_);
  return start_locked(time);
}

Status AudioOut::start_locked(double time) {
  if (started_) return Status::from_error(stats_.error);
  started_ = true;
  if (!options_.enabled) {
    stats_.error = "audio output is off";
    return Status::from_error(stats_.error);
  }
  std::vector<std::string> args = {options_.player};
  for (std::string a : options_.arguments) {
    if (const auto at = a.find("{rate}"); at != std::string::npos)
      a.replace(at, 6, std::to_string(options_.sampleRate));
    args.push_back(std::move(a));
  }
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    stats_.error = detail::errno_text("pipe", errno);
    return Status::from_error(stats_.error);
  }
  std::string error;
  pid_ = detail::spawn(args, fds[0], -1, {}, error);
  ::close(fds[0]);
  if (pid_ < 0) {
    ::close(fds[1]);
    stats_.error = error;
    return Status::from_error(stats_.error);
  }
  fd_ = fds[1];
  startTime_ = time;
  anchorTime_ = time;
  anchorWall_ = std::chrono::steady_clock::now();
  stats_.running = true;
  thread_ = std::thread([this] { writer_main(); });
  return {};
}

void AudioOut::observe(double time, const std::vector<SpeechAudio>& utterances) {
  std::lock_guard lock(m_);
  // Started under the same lock as the first observation: the writer cannot write a block
  // before the speech already listed is in the track (on a loaded machine it could, and the
  // start of an utterance due in the first lead was written as silence).
  if (!started_) static_cast<void>(start_locked(time));  // a failure stays in stats()
  if (!stats_.running) return;
  track_.observe(time, utterances);
  // The clock thread steps at the time it is: this observation is "now".
  anchorTime_ = time;
  anchorWall_ = std::chrono::steady_clock::now();
  cv_.notify_one();
}

void AudioOut::writer_main() {
  // Playback is a courtesy: whatever escapes (out of memory) stops it, said once, and never
  // ends the process.
  try {
    writer_loop();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vagus: speech playback stopped: %s\n", e.what());
    std::lock_guard lock(m_);
    stats_.running = false;
    stats_.error = std::string("speech playback stopped: ") + e.what();
  }
}

void AudioOut::writer_loop() {
  const int rate = options_.sampleRate;
  const auto blockSamples = std::max<std::int64_t>(1, std::llround(options_.block * rate));
  std::vector<std::int32_t> acc;
  std::unique_lock lock(m_);
  // The next sample to write, on the grid time = next / rate; the first is the start time.
  std::int64_t next = std::llround(startTime_ * rate);
  while (!quit_) {
    const double now = now_locked();
    const auto nowSample = std::llround(now * rate);
    if (next < nowSample - blockSamples) {
      // Behind the clock (a write blocked, or a virtual clock jumped): what is past is past.
      stats_.skippedSamples += static_cast<std::uint64_t>(nowSample - next);
      next = nowSample;
      ++stats_.skips;
    }
    if (next >= std::llround((now + options_.lead) * rate)) {
      cv_.wait_for(lock, std::chrono::duration<double>(options_.block / 2));
      continue;
    }
    const double t0 = static_cast<double>(next) / rate;
    acc.assign(static_cast<std::size_t>(blockSamples), 0);
    track_.accumulate(t0, rate, acc);
    track_.forget_before(t0 - 1.0);  // closed segments long past cannot be heard again
    lock.unlock();
    std::vector<std::int16_t> pcm = clip_to_pcm16(acc);
    if constexpr (std::endian::native == std::endian::big)
      for (auto& s : pcm) {
        const auto u = static_cast<std::uint16_t>(s);
        s = static_cast<std::int16_t>(static_cast<std::uint16_t>((u >> 8) | (u << 8)));
      }
    std::string error;
    const bool ok = detail::write_all(fd_, reinterpret_cast<const std::uint8_t*>(pcm.data()),
                                      pcm.size() * sizeof(std::int16_t), error);
    lock.lock();
    if (!ok) {
      stats_.running = false;
      stats_.error = options_.player + ": " + error;
      break;
    }
    next += blockSamples;
    stats_.samplesWritten += static_cast<std::uint64_t>(blockSamples);
  }
}

void AudioOut::stop() {
  {
    std::lock_guard lock(m_);
    quit_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (fd_ >= 0) {
    ::close(fd_);  // end of input: the player plays out what it has and exits
    fd_ = -1;
  }
  if (pid_ > 0) {
    const int status = detail::wait_child(pid_);
    pid_ = -1;
    std::lock_guard lock(m_);
    stats_.running = false;
    if (!detail::exited_ok(status) && stats_.error.empty())
      stats_.error = detail::exit_text(options_.player, status, {});
  }
}

AudioOutStats AudioOut::stats() const {
  std::lock_guard lock(m_);
  return stats_;
}

}  // namespace vagus::media
