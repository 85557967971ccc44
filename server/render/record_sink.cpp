#include "vagus/server/record_sink.h"

#include "instruction_text.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <exception>
#include <system_error>
#include <utility>

#include "vagus/feedback.h"
#include "vagus/server/output_path.h"
#include "vagus/server/take_owner.h"

namespace vagus::server {
namespace {

namespace fs = std::filesystem;

void log(const std::string& line) { std::fprintf(stderr, "vagusd: %s\n", line.c_str()); }

using detail::warning;

bool has_mp4_extension(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".mp4";
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

// The owner of a --record recording: the operator; no client connection is named so.
constexpr const char* kCommandLineOwner = "operator (--record)";

constexpr const char* kUsage = "<?vagus record start PATH?> or <?vagus record stop?>";

}  // namespace

RecordSink::RecordSink(RecordOptions options) : options_(std::move(options)) {
  pendingCommandLine_ = !options_.recordPath.empty();
}

RecordSink::~RecordSink() { stop(); }

void RecordSink::attach(LineSender send) { send_ = std::move(send); }

bool RecordSink::ensure_thread() {
  if (thread_.joinable()) return true;
  {
    std::lock_guard lock(m_);
    if (quit_) return false;  // stopped: nothing is recorded any more
  }
  thread_ = std::thread([this] { encoder_main(); });
  return true;
}

void RecordSink::start() { ensure_thread(); }

void RecordSink::reply(ClientId client, bool answer, const std::string& line) {
  if (answer) {
    if (send_) send_(client, line);
  } else {
    log(line);
  }
}

void RecordSink::enqueue(Command command) {
  {
    std::lock_guard lock(m_);
    queue_.push_back(std::move(command));
  }
  cv_.notify_one();
}

void RecordSink::sync_failure() {
  if (active_ && failedGeneration_.load() == generation_) {
    active_ = false;
    accepting_ = false;
    track_.clear();
  }
}

fs::path RecordSink::resolve_path(std::string_view path) const {
  fs::path p(path);
  if (p.is_relative()) p = fs::path(options_.outputDir) / p;
  return p.lexically_normal();
}

void RecordSink::begin(ClientId client, std::string_view owner, bool answer,
                       std::string_view asked, double time) {
  sync_failure();
  auto refuse = [&](const std::string& why, bml::WarningType type) {
    {
      std::lock_guard lock(m_);
      ++stats_.failed;
      stats_.lastError = why;
    }
    reply(client, answer, answer ? warning(why, type) : "--record: " + why);
  };
  if (active_) {
    std::string current;
    {
      std::lock_guard lock(m_);
      current = stats_.path;
    }
    return refuse("already recording " + current + " (one recording at a time)",
                  bml::WarningType::CannotCreateBehaviour);
  }
  if (asked.empty()) return refuse("<?vagus record start PATH?> needs a path (an .mp4 file)",
                                   bml::WarningType::ParsingFailure);
  if (Status rule = check_output_path(asked); !rule.ok())
    return refuse("recording " + quote_output_path(asked) + " not started: " + rule.message(),
                  bml::WarningType::ParsingFailure);
  const fs::path file = resolve_path(asked);
  if (!has_mp4_extension(file))
    return refuse("recording " + std::string(asked) + " not started: the path must end in .mp4",
                  bml::WarningType::ParsingFailure);
  if (!ensure_thread())
    return refuse("recording " + std::string(asked) + " not started: the recorder has stopped",
                  bml::WarningType::CannotCreateBehaviour);
  ++generation_;
  active_ = true;
  owner_ = std::string(owner);
  track_.clear();
  Command c;
  c.kind = Command::Kind::Start;
  c.client = client;
  c.answer = answer;
  c.generation = generation_;
  c.file = file;
  c.asked = std::string(asked);
  c.time = time;
  {
    std::lock_guard lock(m_);
    stats_.recording = true;
    stats_.path = file.string();
    stats_.frames = 0;
    c.droppedBefore = stats_.framesDropped;
  }
  enqueue(std::move(c));
  // Frames are taken from now on; the Start is ahead of them in the queue.
  acceptGeneration_ = generation_;
  accepting_ = true;
}

void RecordSink::end(ClientId client, std::string_view asker, bool answer, double time) {
  sync_failure();
  if (!active_) {
    reply(client, answer, warning("not recording (" + std::string(kUsage) + ")"));
    return;
  }
  if (answer) {
    std::string current;
    {
      std::lock_guard lock(m_);
      current = stats_.path;
    }
    if (std::string why = foreign_stop_refusal("recording " + current, owner_, asker,
                                               options_.allowForeignStop);
        !why.empty()) {
      reply(client, answer, warning(why));
      return;
    }
  }
  accepting_ = false;
  active_ = false;
  Command c;
  c.kind = Command::Kind::Stop;
  c.client = client;
  c.answer = answer;
  c.generation = generation_;
  c.time = time;
  if (options_.audio) c.audio = std::make_shared<const media::AudioTrack>(std::move(track_));
  track_.clear();
  {
    std::lock_guard lock(m_);
    c.droppedBefore = stats_.framesDropped;
  }
  enqueue(std::move(c));
}

void RecordSink::owner_gone(std::string_view owner) {
  if (active_ && owner_ == owner) owner_ = gone_owner(owner);
}

bool RecordSink::instruction(ClientId client, std::string_view owner, std::string_view command,
                             std::string_view argument, double time, const FaceState& /*state*/) {
  if (command != "record") return false;
  lastTime_ = std::max(lastTime_, time);
  argument = trim(argument);
  const auto space = argument.find_first_of(" \t\r\n");
  const std::string_view verb = argument.substr(0, space);
  const std::string_view rest =
      space == std::string_view::npos ? std::string_view{} : trim(argument.substr(space));
  if (verb == "start") {
    begin(client, owner, true, rest, time);
  } else if (verb == "stop" && rest.empty()) {
    end(client, owner, true, time);
  } else {
    if (send_) send_(client, warning(std::string("unknown record request: ") + kUsage,
                                     bml::WarningType::ParsingFailure));
  }
  return true;
}

void RecordSink::speech(double time, const std::vector<SpeechAudio>& utterances) {
  lastTime_ = std::max(lastTime_, time);
  if (pendingCommandLine_) {
    pendingCommandLine_ = false;
    begin(0, kCommandLineOwner, false, options_.recordPath, time);
  }
  sync_failure();
  if (active_) track_.observe(time, utterances);
}

void RecordSink::tick(double time, const FaceState& /*state*/) {
  lastTime_ = std::max(lastTime_, time);
  if (pendingCommandLine_) {
    pendingCommandLine_ = false;
    begin(0, kCommandLineOwner, false, options_.recordPath, time);
  }
}

void RecordSink::shutting_down(double time, const FaceState& /*state*/) {
  shutdownSeen_ = true;
  shutdownTime_ = time;
}

void RecordSink::stop() {
  sync_failure();
  if (active_) end(0, {}, false, shutdownSeen_ ? shutdownTime_ : lastTime_);
  {
    std::lock_guard lock(m_);
    quit_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();  // every queued file is finished and answered first
}

bool RecordSink::admit_frame(std::uint64_t& generation) {
  if (!accepting_.load(std::memory_order_acquire)) return false;
  generation = acceptGeneration_.load();
  std::lock_guard lock(m_);
  if (quit_) return false;
  if (queuedFrames_ >= options_.maxQueuedFrames) {
    ++stats_.framesDropped;  // the encoder is behind: this slot will repeat the frame before
    return false;
  }
  ++queuedFrames_;
  return true;
}

void RecordSink::on_frame(std::shared_ptr<const vagus::Image> frame, double time) {
  std::uint64_t generation = 0;
  if (!frame || !admit_frame(generation)) return;
  Command c;
  c.kind = Command::Kind::Image;
  c.generation = generation;
  c.time = time;
  c.frame = std::move(frame);
  enqueue(std::move(c));
}

void RecordSink::on_frame(const vagus::Image& frame, double time) {
  std::uint64_t generation = 0;
  if (!admit_frame(generation)) return;
  Command c;
  c.kind = Command::Kind::Image;
  c.generation = generation;
  c.time = time;
  c.frame = std::make_shared<const vagus::Image>(frame);  // outside the lock: 1.2 MB at 640x480
  enqueue(std::move(c));
}

void RecordSink::encoder_main() {
  // Nothing a client sends may end this thread: what escapes is logged, the recording fails
  // with a warning to whoever is waiting, and the encoder keeps serving the queue.
  std::unique_ptr<OutputDir> output;
  while (true) {
    ClientId waiting = 0;
    bool answer = false;
    try {
      if (encoder_loop(output, waiting, answer)) return;
    } catch (const std::exception& e) {
      log(std::string("recorder: ") + e.what());
      {
        std::lock_guard g(m_);
        ++stats_.failed;
        stats_.recording = false;
        stats_.lastError = e.what();
      }
      failedGeneration_ = generation_seen_.load();
      reply(waiting, answer, warning(std::string("recording failed: ") + e.what()));
    }
  }
}

bool RecordSink::encoder_loop(std::unique_ptr<OutputDir>& output, ClientId& waiting,
                              bool& answer) {
  media::VideoWriter writer;
  struct Current {
    bool live = false;
    std::uint64_t generation = 0;
    fs::path file;
    double origin = 0.0;
    std::uint64_t droppedAtStart = 0;
    std::uint64_t sizeRejected = 0;
    OutputPlace place;
    WorkFolder work;
  } cur;
  // An unfinished recording leaves nothing behind but what was there before.
  struct Discard {
    Current& c;
    media::VideoWriter& w;
    ~Discard() {
      if (w.is_open()) w.abort();
      if (c.place.folder) OutputDir::remove_work_folder(c.place.folder.get(), c.work);
    }
  } discard{cur, writer};
  auto release = [&cur] {
    if (cur.place.folder) OutputDir::remove_work_folder(cur.place.folder.get(), cur.work);
    cur.work = {};
    cur.place = {};
  };

  std::unique_lock lock(m_);
  while (true) {
    cv_.wait(lock, [this] { return quit_ || !queue_.empty(); });
    if (queue_.empty()) break;  // quit_, and everything queued before it is done
    Command c = std::move(queue_.front());
    queue_.pop_front();
    if (c.kind == Command::Kind::Image) --queuedFrames_;
    lock.unlock();
    if (c.kind != Command::Kind::Image) {
      waiting = c.client;
      answer = c.answer;
      generation_seen_ = c.generation;
    }

    switch (c.kind) {
      case Command::Kind::Start: {
        if (writer.is_open()) writer.abort();
        release();
        if (!output) output = std::make_unique<OutputDir>(options_.outputDir);
        // Confined: the folders on the way opened without following symlinks, and ffmpeg's
        // temporaries in a fresh private folder beside the destination.
        OutputPlace place = output->place(c.asked);
        std::string error = place.error;
        WorkFolder work;
        if (error.empty()) {
          work = OutputDir::make_work_folder(place);
          error = work.error;
        }
        if (error.empty()) {
          media::VideoOptions vo;
          vo.width = options_.width;
          vo.height = options_.height;
          vo.fps = options_.fps;
          vo.crf = options_.crf;
          vo.preset = options_.preset;
          vo.timeOrigin = c.time;
          vo.ffmpeg = options_.ffmpeg;
          vo.niceness = kRecordEncoderNiceness;
          vo.stallTimeout = kRecordStallTimeout;
          vo.finishTimeout = kRecordFinishTimeout;
          error = writer.open_in(work.folder.get(), vo).message();
        }
        if (!error.empty() && place.folder) OutputDir::remove_work_folder(place.folder.get(), work);
        if (!error.empty()) {
          failedGeneration_ = c.generation;
          cur.live = false;
          {
            std::lock_guard g(m_);
            ++stats_.failed;
            stats_.recording = false;
            stats_.lastError = error;
          }
          reply(c.client, c.answer,
                c.answer ? warning("recording " + c.asked + " not started: " + error)
                         : "--record " + c.asked + " not started: " + error);
          break;
        }
        cur = {true, c.generation, c.file, c.time, c.droppedBefore, 0, std::move(place),
               std::move(work)};
        reply(c.client, c.answer,
              c.answer ? "<?vagus record start " + c.file.string() + "?>"
                       : "recording to " + c.file.string());
        break;
      }
      case Command::Kind::Image: {
        if (cur.live && c.generation == cur.generation && writer.is_open()) {
          const vagus::Image& f = *c.frame;
          if (f.width != options_.width || f.height != options_.height) {
            if (cur.sizeRejected++ == 0)
              log("recording " + cur.file.string() + ": frames of " + std::to_string(f.width) +
                  "x" + std::to_string(f.height) + " skipped (recording " +
                  std::to_string(options_.width) + "x" + std::to_string(options_.height) + ")");
          } else {
            writer.add_frame(f.rgba.data(), f.rgba.size(), c.time);
          }
          std::lock_guard g(m_);
          stats_.frames = writer.frames();
        }
        break;
      }
      case Command::Kind::Stop: {
        if (!cur.live || c.generation != cur.generation) {
          // The start failed after this stop was queued; the failure was answered then.
          reply(c.client, c.answer, warning("not recording (the recording had not started)"));
          break;
        }
        if (c.audio) {
          const int rate = c.audio->sample_rate();
          writer.set_audio(c.audio->mix(cur.origin, c.time, rate), rate);
        }
        media::VideoResult r = writer.finish(c.time);
        cur.live = false;
        if (r.ok) {
          // Replaces an earlier recording of that name only when it is a regular file.
          r.error = OutputDir::commit(cur.work.folder.get(), media::kFinishedVideoName,
                                      cur.place.folder.get(), cur.place.name)
                        .message();
          r.ok = r.error.empty();
          r.path = cur.file;
        }
        release();
        const std::uint64_t dropped = c.droppedBefore - cur.droppedAtStart;
        {
          std::lock_guard g(m_);
          stats_.recording = false;
          stats_.frames = r.frames;
          ++(r.ok ? stats_.recordings : stats_.failed);
          if (!r.ok) stats_.lastError = r.error;
        }
        if (r.ok) {
          char fields[128];
          std::snprintf(fields, sizeof fields, "frames=%llu duration=%.3f dropped=%llu",
                        static_cast<unsigned long long>(r.frames), r.duration,
                        static_cast<unsigned long long>(dropped));
          reply(c.client, c.answer,
                c.answer ? "<?vagus record stop " + std::string(fields) + " " + r.path.string() + "?>"
                         : "recorded " + r.path.string() + " (" + fields + ")");
        } else {
          reply(c.client, c.answer,
                c.answer ? warning("recording " + cur.file.string() + " failed: " + r.error)
                         : "recording " + cur.file.string() + " failed: " + r.error);
        }
        break;
      }
    }
    waiting = 0;  // answered: an exception from here on is only logged
    answer = false;
    lock.lock();
  }
  lock.unlock();
  return true;  // Discard: only open when no stop was queued (never: stop() queues one)
}

RecordStats RecordSink::stats() const {
  std::lock_guard lock(m_);
  return stats_;
}

std::string RecordSink::status() const {
  const bool recording = active_ && failedGeneration_.load() != generation_;
  RecordStats s = stats();
  return std::string(" recording=") + (recording ? "1" : "0") +
         " recordFrames=" + std::to_string(s.frames) +
         " recordDropped=" + std::to_string(s.framesDropped);
}

}  // namespace vagus::server
