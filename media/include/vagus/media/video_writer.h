// VideoWriter: RGBA frames (and an optional mono speech track) into an H.264 MP4 through an
// ffmpeg child process.
//
//   vagus::media::VideoWriter writer;
//   vagus::media::VideoOptions o{.width = 640, .height = 480, .fps = 30};
//   if (auto error = writer.open("take.mp4", o); !error.empty()) report(error);
//   writer.add_frame(frame.rgba.data(), frame.rgba.size(), time);   // as frames come
//   writer.set_audio(track.mix(o.timeOrigin, end, rate), rate);     // optional
//   vagus::media::VideoResult r = writer.finish(end);                // waits for ffmpeg
//
// Constant frame rate, placed by time: frame k of the file shows realizer time
// timeOrigin + k / fps. A frame given with its realizer time goes into the slot nearest that
// time; slots it skipped repeat the frame shown before (what was on screen then), and a frame
// whose slot is already filled is dropped. So a real-time recording whose renderer delivers
// irregularly, late or faster than fps still has the duration of the time it covered, and
// offline rendering (one frame per slot) is written frame for frame.
//
// ffmpeg runs without a shell (posix_spawnp: paths stay literal, and the child is created
// without copying a large parent's page tables), reads raw RGBA on a pipe and writes libx264
// yuv420p. Audio is muxed at finish(): the speech of a recording is only final once it ends
// (an interruption cuts an utterance that was already scheduled), so the track is written to
// a temporary WAV and joined to the finished video in a second ffmpeg pass (video copied,
// audio encoded as AAC) rather than streamed on a second pipe, which would also need the two
// pipes interleaved exactly as ffmpeg reads them. Everything is written under temporary names
// beside the output and renamed at the end with +faststart: the path holds either nothing
// new or a complete file that plays. Errors are values; SIGPIPE is never raised by a dying
// ffmpeg (blocked on the writing thread while it writes).
//
// Not thread-safe: one thread opens, adds and finishes.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "vagus/status.h"

namespace vagus::media {

inline constexpr double kDefaultVideoFps = 30.0;
inline constexpr double kMaxVideoFps = 240.0;
inline constexpr int kDefaultCrf = 18;        // libx264: visually lossless for a face
inline constexpr int kMaxCrf = 51;
inline constexpr int kMaxVideoSide = 8192;    // pixels, each of width and height
// Longest file: a frame time further than this from timeOrigin is refused, so one bad time
// cannot make the writer fill hours of duplicates.
inline constexpr double kMaxVideoDuration = 4.0 * 3600.0;
inline constexpr int kDefaultAacRate = 48000;       // the MP4's audio rate (ffmpeg resamples)
inline constexpr int kDefaultAacBitrateKbps = 128;
inline constexpr double kDefaultStallTimeout = 60.0;    // s without ffmpeg reading
inline constexpr double kDefaultFinishTimeout = 600.0;  // s for ffmpeg to finish
// The finished file's name in the folder given to VideoWriter::open_in().
inline constexpr const char* kFinishedVideoName = "take.mp4";

struct VideoOptions {
  int width = 0, height = 0;     // every frame must be this size; both even (yuv420p)
  double fps = kDefaultVideoFps;
  int crf = kDefaultCrf;         // 0..51
  std::string preset = "medium";  // libx264 preset ("veryfast" for live recording)
  double timeOrigin = 0.0;        // realizer time of frame 0 and of audio sample 0
  std::string ffmpeg = "ffmpeg";  // the program, looked up on PATH
  // libx264 threads; 0 lets ffmpeg choose. 1 makes the same frames give the same bytes
  // (stimulus sets compare checksums across shards and machines).
  int threads = 0;
  int aacRate = kDefaultAacRate;
  int aacBitrateKbps = kDefaultAacBitrateKbps;
  // ffmpeg's nice value relative to this process (0..19): a live recorder lowers it so that
  // encoding never wins a busy core from the threads that carry feedback.
  int niceness = 0;
  // An ffmpeg that takes no bytes of a frame for stallTimeout seconds, or has not finished
  // finishTimeout seconds after its input ended, has hung (stopped, deadlocked, a disk that
  // does not answer): it is killed and the file fails with a message, so neither add_frame()
  // nor finish() can block for ever. Generous by default (a 4K medium-preset tail takes tens
  // of seconds on two cores).
  double stallTimeout = kDefaultStallTimeout;
  double finishTimeout = kDefaultFinishTimeout;
};

struct VideoResult {
  bool ok = false;
  std::string error;             // why not, with ffmpeg's last message when it had one
  std::filesystem::path path;    // the file written
  std::uint64_t frames = 0;      // in the file (duplicates included)
  std::uint64_t framesGiven = 0; // add_frame() calls with a valid frame
  std::uint64_t duplicated = 0;  // slots filled by repeating the frame before
  std::uint64_t dropped = 0;     // frames whose slot was already filled (or before timeOrigin)
  std::uint64_t rejected = 0;    // wrong size, or beyond kMaxVideoDuration
  double duration = 0.0;         // frames / fps
  bool audio = false;            // an audio stream was muxed
  double audioDuration = 0.0;    // of the PCM given, trimmed or padded to `duration`
};

class VideoWriter {
 public:
  VideoWriter() = default;
  ~VideoWriter();  // an unfinished file is abandoned: ffmpeg is stopped, temporaries removed
  VideoWriter(const VideoWriter&) = delete;
  VideoWriter& operator=(const VideoWriter&) = delete;

  // Starts ffmpeg writing to a temporary file beside `path` (its folder must exist).
  // Ok, or why not (bad options, no ffmpeg on PATH, cannot spawn).
  Status open(const std::filesystem::path& path, const VideoOptions& options);
  // The same into `folder`: a private, empty folder the caller made and keeps open until
  // finish() or abort() (vagusd's confined output paths). ffmpeg reaches it through the
  // inherited descriptor (/proc/self/fd/N), so no path component is resolved again, and
  // finish() leaves the finished file there as kFinishedVideoName for the caller to move.
  Status open_in(int folder, const VideoOptions& options);
  bool is_open() const { return pid_ > 0; }
  const VideoOptions& options() const { return options_; }

  // One RGBA frame (width * height * 4 bytes, rows top to bottom) shown at realizer `time`.
  // false when it was not written: wrong size, too far in time, or the encoder failed (then
  // finish() says why). A dropped early frame is not a failure.
  bool add_frame(const std::uint8_t* rgba, std::size_t bytes, double time);

  // The speech track: mono PCM16 at `sampleRate`, sample 0 at timeOrigin. At finish() it is
  // trimmed or padded with silence to the video's duration. Replaces an earlier one.
  void set_audio(std::vector<std::int16_t> pcm, int sampleRate);

  // Fills the slots up to realizer time `endTime` with the last frame (NaN: ends after the
  // last frame placed), closes the pipe, waits for ffmpeg, muxes the audio and renames the
  // file into place. Blocks until the file is final. A writer with no frame fails.
  VideoResult finish(double endTime = std::numeric_limits<double>::quiet_NaN());

  // Stops ffmpeg and removes the temporaries without writing `path`.
  void abort();

  // Frames in the file so far (slots filled).
  std::uint64_t frames() const { return next_; }

 private:
  bool write_frame(const std::uint8_t* rgba);
  void cleanup();
  Status start(const VideoOptions& options);

  // open_in(): the caller's folder, kept open in ffmpeg too; -1 for open(path).
  int folder_ = -1;

  VideoOptions options_;
  std::filesystem::path path_, videoTmp_, audioTmp_, muxTmp_, logTmp_;
  pid_t pid_ = -1;
  int fd_ = -1;
  std::string error_;              // first write error
  std::uint64_t next_ = 0;         // next slot
  std::vector<std::uint8_t> last_; // the frame in the last filled slot
  std::vector<std::int16_t> audio_;
  int audioRate_ = 0;
  bool haveAudio_ = false;
  VideoResult result_;
};

// What ffprobe says of one stream of a file (tests, tools): `kind` selects it as ffprobe's
// -select_streams does ("v:0", "a:0"); present = false when absent or ffprobe failed.
struct ProbedStream {
  bool present = false;
  std::string codec;
  int width = 0, height = 0, sampleRate = 0;
  std::uint64_t frames = 0;  // counted packets (video: frames)
  double duration = 0.0;     // seconds, from the stream's own time base
};
ProbedStream probe_stream(const std::filesystem::path& path, const std::string& kind,
                          const std::string& ffprobe = "ffprobe");

}  // namespace vagus::media
