// AudioOut: plays the timeline's speech live on the sound device through a player process
// (aplay by default) that reads raw mono PCM16 on its stdin.
//
//   vagus::media::AudioOut out({.enabled = true});
//   out.observe(t, realizer.speech_audio());   // clock thread, after every step (real time)
//   ...
//   out.stop();
//
// The clock thread only updates an AudioTrack under a mutex and notes which realizer time is
// "now" on the steady clock. A writer thread mixes the track in blocks and keeps the player
// `lead` seconds ahead of that clock: an interruption is heard within lead + block (plus
// the player's own buffer), since audio already handed over cannot be taken back. Meant for
// real time; with a virtual clock that jumps, the writer skips to the new time.
// Playback is optional: without a player (aplay absent, no sound device) start() says why
// and nothing else changes.
#pragma once

#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "vagus/media/audio_track.h"
#include "vagus/realizer.h"
#include "vagus/status.h"

namespace vagus::media {

inline constexpr double kDefaultAudioOutLead = 0.1;    // seconds written ahead of the clock
inline constexpr double kDefaultAudioOutBlock = 0.02;  // seconds per write
inline constexpr double kMaxAudioOutLead = 2.0;

struct AudioOutOptions {
  bool enabled = false;
  std::string player = "aplay";
  // The player's arguments; "{rate}" becomes the sample rate. The default has aplay read raw
  // S16_LE mono from stdin with a 100 ms device buffer.
  std::vector<std::string> arguments = {"-q", "-t", "raw", "-f", "S16_LE", "-c", "1",
                                        "-r", "{rate}", "-B", "100000", "-"};
  int sampleRate = kDefaultAudioRate;  // espeak-ng's rate: utterances are copied unresampled
  double lead = kDefaultAudioOutLead;  // (0, kMaxAudioOutLead]
  double block = kDefaultAudioOutBlock;  // (0, lead]
};

struct AudioOutStats {
  bool running = false;
  std::string error;             // why the player could not start or stopped
  std::uint64_t samplesWritten = 0;
  std::uint64_t skips = 0;       // times the writer fell behind the clock and jumped ahead
  std::uint64_t skippedSamples = 0;  // samples of the grid jumped over, never written
};

class AudioOut {
 public:
  explicit AudioOut(AudioOutOptions options);
  ~AudioOut();  // stop()
  AudioOut(const AudioOut&) = delete;
  AudioOut& operator=(const AudioOut&) = delete;

  // Starts the player and the writer at realizer time `time` (now). Ok, or why not.
  // observe() calls it on first use when it was not called.
  Status start(double time);
  // The speech list at realizer time `time`, which is now. Clock thread; takes a mutex briefly.
  void observe(double time, const std::vector<SpeechAudio>& utterances);
  // Stops the writer, closes the player's stdin and waits for it to play out and exit.
  void stop();

  AudioOutStats stats() const;
  const AudioOutOptions& options() const { return options_; }

 private:
  Status start_locked(double time);  // start(), with m_ held
  void writer_main();
  void writer_loop();
  double now_locked() const;  // realizer time now, from the last observation

  AudioOutOptions options_;
  std::thread thread_;
  pid_t pid_ = -1;
  int fd_ = -1;

  mutable std::mutex m_;
  std::condition_variable cv_;
  bool quit_ = false, started_ = false;
  AudioTrack track_;
  double startTime_ = 0.0;   // realizer time of the first sample written
  double anchorTime_ = 0.0;
  std::chrono::steady_clock::time_point anchorWall_{};
  AudioOutStats stats_;
};

}  // namespace vagus::media
