#include "vagus/media/video_writer.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "process.h"
#include "vagus/media/wav.h"

namespace vagus::media {
namespace {

namespace fs = std::filesystem;
using detail::errno_text;
using detail::exit_text;
using detail::exited_ok;
using detail::spawn;
using detail::wait_child;
using detail::write_all;

std::string number(double v) {
  std::ostringstream s;
  s.precision(12);
  s << v;
  return s.str();
}

fs::path with_suffix(const fs::path& p, const char* suffix) {
  fs::path out = p;
  out += suffix;
  return out;
}

std::string check(const VideoOptions& options) {
  if (options.width < 2 || options.height < 2 || options.width > kMaxVideoSide ||
      options.height > kMaxVideoSide)
    return "frame size " + std::to_string(options.width) + "x" + std::to_string(options.height) +
           " out of range (2.." + std::to_string(kMaxVideoSide) + ")";
  if (options.width % 2 || options.height % 2)
    return "MP4 (yuv420p) needs an even width and height";
  if (!(options.fps > 0.0 && options.fps <= kMaxVideoFps))
    return "frame rate must be in (0, " + number(kMaxVideoFps) + "]";
  if (options.crf < 0 || options.crf > kMaxCrf) return "crf must be in 0..51";
  if (!std::isfinite(options.timeOrigin)) return "time origin must be finite";
  return {};
}

}  // namespace

VideoWriter::~VideoWriter() { abort(); }

Status VideoWriter::open(const fs::path& path, const VideoOptions& options) {
  if (is_open()) return Status::failure("already open");
  if (std::string e = check(options); !e.empty()) return Status::failure(e);
  if (path.empty()) return Status::failure("no output path");
  {
    // ffmpeg's log goes beside the output: a missing folder would otherwise look like a
    // missing ffmpeg (posix_spawn reports both as ENOENT).
    std::error_code ec;
    const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
    if (!fs::is_directory(folder, ec))
      return Status::failure("folder " + folder.string() + " does not exist");
  }
  folder_ = -1;
  path_ = path;
  videoTmp_ = with_suffix(path, ".part.mp4");
  audioTmp_ = with_suffix(path, ".part.wav");
  muxTmp_ = with_suffix(path, ".part2.mp4");
  logTmp_ = with_suffix(path, ".part.log");
  return start(options);
}

Status VideoWriter::open_in(int folder, const VideoOptions& options) {
  if (is_open()) return Status::failure("already open");
  if (folder < 0) return Status::failure("no output folder");
  if (std::string e = check(options); !e.empty()) return Status::failure(e);
  folder_ = folder;
  const fs::path base = "/proc/self/fd/" + std::to_string(folder);
  path_ = base / kFinishedVideoName;
  videoTmp_ = base / "video.mp4";
  audioTmp_ = base / "audio.wav";
  muxTmp_ = base / "muxed.mp4";
  logTmp_ = base / "ffmpeg.log";
  return start(options);
}

Status VideoWriter::start(const VideoOptions& options) {
  options_ = options;
  result_ = {};
  result_.path = path_;
  error_.clear();
  next_ = 0;
  last_.clear();

  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return Status::failure(errno_text("pipe", errno));
  std::vector<std::string> args = {
      options.ffmpeg, "-hide_banner", "-nostats", "-loglevel", "error", "-y",
      "-f", "rawvideo", "-pix_fmt", "rgba",
      "-s", std::to_string(options.width) + "x" + std::to_string(options.height),
      "-r", number(options.fps), "-i", "-",
      "-c:v", "libx264", "-preset", options.preset, "-crf", std::to_string(options.crf)};
  if (options.threads > 0) args.insert(args.end(), {"-threads", std::to_string(options.threads)});
  args.insert(args.end(), {"-pix_fmt", "yuv420p", "-movflags", "+faststart", "-f", "mp4",
                           videoTmp_.string()});
  std::string error;
  pid_ = spawn(args, fds[0], -1, logTmp_, error, folder_);
  ::close(fds[0]);
  if (pid_ < 0) {
    ::close(fds[1]);
    cleanup();
    return Status::failure(error);
  }
  fd_ = fds[1];
  // Non-blocking, so a write can give up on an ffmpeg that has stopped reading (write_all).
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL) | O_NONBLOCK);
  if (options.niceness > 0) {
    // Best effort: a lower priority is only a courtesy to the rest of the process.
    errno = 0;
    const int base = ::getpriority(PRIO_PROCESS, 0);
    if (errno == 0) ::setpriority(PRIO_PROCESS, static_cast<id_t>(pid_), std::min(base + options.niceness, 19));
  }
  return {};
}

bool VideoWriter::write_frame(const std::uint8_t* rgba) {
  if (!error_.empty()) return false;
  const std::size_t bytes =
      static_cast<std::size_t>(options_.width) * static_cast<std::size_t>(options_.height) * 4;
  if (!write_all(fd_, rgba, bytes, error_, options_.stallTimeout)) return false;
  ++next_;
  return true;
}

bool VideoWriter::add_frame(const std::uint8_t* rgba, std::size_t bytes, double time) {
  if (!is_open() || !error_.empty()) return false;
  const std::size_t expected =
      static_cast<std::size_t>(options_.width) * static_cast<std::size_t>(options_.height) * 4;
  if (!rgba || bytes != expected || !std::isfinite(time)) {
    ++result_.rejected;
    return false;
  }
  const double offset = (time - options_.timeOrigin) * options_.fps;
  if (offset > kMaxVideoDuration * options_.fps) {
    ++result_.rejected;
    return false;
  }
  ++result_.framesGiven;
  const double slotD = std::round(offset);
  if (slotD < static_cast<double>(next_)) {
    ++result_.dropped;  // its slot is filled (or lies before the origin)
    return true;
  }
  const auto slot = static_cast<std::uint64_t>(slotD);
  // Slots with no frame of their own showed the frame before; the very first frame also
  // stands for the slots before it (the recording began before anything was drawn).
  const std::uint8_t* fill = last_.empty() ? rgba : last_.data();
  while (next_ < slot) {
    if (!write_frame(fill)) return false;
    ++result_.duplicated;
  }
  if (!write_frame(rgba)) return false;
  last_.assign(rgba, rgba + bytes);
  return true;
}

void VideoWriter::set_audio(std::vector<std::int16_t> pcm, int sampleRate) {
  audio_ = std::move(pcm);
  audioRate_ = sampleRate;
  haveAudio_ = sampleRate > 0;
}

VideoResult VideoWriter::finish(double endTime) {
  VideoResult r = result_;
  if (!is_open()) {
    r.error = "not open";
    return r;
  }
  if (std::isfinite(endTime) && !last_.empty() && error_.empty()) {
    const double end = std::min((endTime - options_.timeOrigin) * options_.fps,
                                kMaxVideoDuration * options_.fps);
    const auto target = static_cast<std::uint64_t>(std::max(0.0, std::round(end)));
    const std::vector<std::uint8_t> hold = last_;
    while (next_ < target && write_frame(hold.data())) ++r.duplicated;
  }
  ::close(fd_);
  fd_ = -1;
  bool hung = false;
  const int status =
      wait_child(pid_, error_.empty() ? options_.finishTimeout : std::min(5.0, options_.stallTimeout), &hung);
  pid_ = -1;
  r.frames = next_;
  r.duration = static_cast<double>(next_) / options_.fps;
  std::error_code ec;
  if (next_ == 0) {
    r.error = "no frames were given";
    cleanup();
    return r;
  }
  if (!error_.empty() || !exited_ok(status)) {
    // ffmpeg's own message says more than a broken pipe; a hang says itself.
    const bool stalled = error_.find("stalled") != std::string::npos;
    if (hung && error_.empty())
      r.error = options_.ffmpeg + " did not finish within " + number(options_.finishTimeout) +
                " s of its last frame and was stopped";
    else if (stalled)
      r.error = options_.ffmpeg + ": " + error_ + "; it was stopped";
    else
      r.error = exited_ok(status) ? error_ : exit_text(options_.ffmpeg, status, logTmp_);
    cleanup();
    return r;
  }
  fs::path final = videoTmp_;
  if (haveAudio_) {
    // Exactly the video's duration, so both streams end together.
    const auto samples = static_cast<std::size_t>(std::llround(r.duration * audioRate_));
    audio_.resize(samples, 0);
    r.audio = true;
    r.audioDuration = static_cast<double>(samples) / audioRate_;
    if (std::string e = write_wav(audioTmp_, audio_, audioRate_); !e.empty()) {
      r.error = "audio: " + e;
      cleanup();
      return r;
    }
    const std::vector<std::string> args = {
        options_.ffmpeg, "-hide_banner", "-nostats", "-loglevel", "error", "-y",
        "-i", videoTmp_.string(), "-i", audioTmp_.string(),
        "-map", "0:v:0", "-map", "1:a:0", "-c:v", "copy",
        "-c:a", "aac", "-b:a", std::to_string(options_.aacBitrateKbps) + "k",
        "-ar", std::to_string(options_.aacRate), "-movflags", "+faststart",
        "-f", "mp4", muxTmp_.string()};
    std::string error;
    const pid_t mux = spawn(args, -1, -1, logTmp_, error, folder_);
    if (mux < 0) {
      r.error = error;
      cleanup();
      return r;
    }
    bool muxHung = false;
    const int muxStatus = wait_child(mux, options_.finishTimeout, &muxHung);
    if (!exited_ok(muxStatus)) {
      r.error = "muxing the audio: " + (muxHung ? options_.ffmpeg + " did not finish within " +
                                                      number(options_.finishTimeout) + " s"
                                                : exit_text(options_.ffmpeg, muxStatus, logTmp_));
      cleanup();
      return r;
    }
    final = muxTmp_;
  }
  fs::rename(final, path_, ec);
  if (ec) r.error = "cannot rename " + final.string() + " to " + path_.string() + ": " + ec.message();
  r.ok = !ec;
  cleanup();
  audio_.clear();
  haveAudio_ = false;
  return r;
}

void VideoWriter::abort() {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  if (pid_ > 0) {
    ::kill(pid_, SIGTERM);
    wait_child(pid_, 5.0);  // then SIGKILL: an abandoned file is not worth a hang
    pid_ = -1;
  }
  if (!path_.empty()) cleanup();
}

void VideoWriter::cleanup() {
  std::error_code ec;
  for (const fs::path* p : {&videoTmp_, &audioTmp_, &muxTmp_, &logTmp_})
    if (!p->empty()) fs::remove(*p, ec);
  last_.clear();
  last_.shrink_to_fit();
}

ProbedStream probe_stream(const fs::path& path, const std::string& kind, const std::string& ffprobe) {
  ProbedStream out;
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return out;
  const std::vector<std::string> args = {
      ffprobe, "-v", "error", "-select_streams", kind, "-count_packets", "-show_entries",
      "stream=codec_name,width,height,sample_rate,nb_read_packets,duration",
      "-of", "default=noprint_wrappers=1", path.string()};
  std::string error;
  const pid_t pid = spawn(args, -1, fds[1], {}, error);
  ::close(fds[1]);
  if (pid < 0) {
    ::close(fds[0]);
    return out;
  }
  std::string text;
  char buffer[4096];
  for (ssize_t n; (n = ::read(fds[0], buffer, sizeof buffer)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    text.append(buffer, static_cast<std::size_t>(n));
  }
  ::close(fds[0]);
  if (!exited_ok(wait_child(pid))) return out;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    const std::string key = line.substr(0, eq), value = line.substr(eq + 1);
    out.present = true;
    try {
      if (key == "codec_name") out.codec = value;
      else if (key == "width") out.width = std::stoi(value);
      else if (key == "height") out.height = std::stoi(value);
      else if (key == "sample_rate") out.sampleRate = std::stoi(value);
      else if (key == "nb_read_packets") out.frames = std::stoull(value);
      else if (key == "duration") out.duration = std::stod(value);
    } catch (const std::exception&) {
      // "N/A" and the like: the field stays unset.
    }
  }
  return out;
}

}  // namespace vagus::media
