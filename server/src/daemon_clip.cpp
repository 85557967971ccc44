// Clip recording, on the clock thread: <?vagus clip start PATH?> records every state the
// realizer produces until <?vagus clip stop?> or shutdown; the clip is then playable at once,
// and its file is written off the clock thread (confined under outputDir, output_path.h).
#include <cctype>
#include <exception>
#include <filesystem>
#include <istream>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <utility>

#include "daemon_impl.h"
#include "vagus/server/output_path.h"
#include "vagus/server/take_owner.h"

namespace vagus::server {

using detail::format_time;
using detail::printable;
using detail::warning_line;

void Daemon::Impl::record_clip(std::vector<Output>& batch) {
  if (!clipTake || clipTake->full) return;
  if (lastStep - clipTake->start > opt.maxClipSeconds) {
    clipTake->full = true;
    reply(clipTake->client,
          warning_line("", bml::WarningType::CannotCreateBehaviour,
                       "clip " + clipTake->asked + " is full: max-clip-seconds=" +
                           format_time(opt.maxClipSeconds) +
                           " reached, later frames are not recorded"),
          batch);
    return;
  }
  clipTake->recorder.add(realizer.state());
}

void Daemon::Impl::clip_instruction(ClientId client, const std::string& owner,
                                    std::string_view argument, std::vector<Output>& batch) {
  auto refuse = [&](const std::string& why,
                    bml::WarningType type = bml::WarningType::ParsingFailure) {
    reply(client, warning_line("", type, why), batch);
  };
  std::istringstream words{std::string(argument)};
  std::string verb;
  words >> verb;
  std::string path;
  std::getline(words >> std::ws, path);
  while (!path.empty() && std::isspace(static_cast<unsigned char>(path.back()))) path.pop_back();
  if (verb == "start") {
    if (clipTake) return refuse("a clip is already being recorded (" + clipTake->asked + ")");
    if (path.empty()) return refuse("<?vagus clip start PATH?> needs a path (a .json file)");
    if (Status rule = check_output_path(path); !rule.ok())
      return refuse("clip " + quote_output_path(path) + " not recorded: " + rule.message());
    std::filesystem::path file(path);
    if (file.extension() != ".json")
      return refuse("clip " + path + " not recorded: the path must end in .json");
    if (!clipOutput) clipOutput = std::make_shared<const OutputDir>(opt.outputDir);
    if (!clipOutput->error().empty())
      return refuse("clip " + path + " not recorded: " + clipOutput->error(),
                    bml::WarningType::CannotCreateBehaviour);
    file = (std::filesystem::path(opt.outputDir) / file).lexically_normal();
    clipTake.emplace();
    clipTake->client = client;
    clipTake->owner = owner;
    clipTake->file = file;
    clipTake->asked = path;
    clipTake->start = lastStep;
    clipTake->recorder.add(realizer.state());
    reply(client, "<?vagus clip start " + file.string() + "?>", batch);
  } else if (verb == "stop") {
    if (!clipTake) return refuse("<?vagus clip stop?> with no clip being recorded");
    if (std::string why = foreign_stop_refusal("clip take " + clipTake->asked, clipTake->owner,
                                               owner, opt.allowForeignStop);
        !why.empty())
      return refuse(why, bml::WarningType::CannotCreateBehaviour);
    finish_clip(client);
  } else {
    refuse("<?vagus clip " + printable(argument) + "?>: expected clip start PATH or clip stop");
  }
}

// Ends the take now: the clip is playable by vg:animation at once (named after the file),
// and its file is written off the clock thread; the answer goes to `client` then.
void Daemon::Impl::finish_clip(ClientId client) {
  ClipTake take = std::move(*clipTake);
  clipTake.reset();
  if (!take.full) take.recorder.add(realizer.state());
  Clip clip = take.recorder.finish(take.file.stem().string());
  std::size_t keys = clip.gaze.size();
  for (const auto& track : clip.tracks) keys += track.keys.size();
  const std::string summary = "frames=" + std::to_string(take.recorder.frames()) +
                              " tracks=" + std::to_string(clip.tracks.size()) +
                              " keys=" + std::to_string(keys) +
                              " duration=" + format_time(lastStep - take.start) +
                              " name=" + clip.name + (take.full ? " full=1" : "");
  std::string text = write_clip(clip);
  realizer.add_clip(std::move(clip));
  if (clipWriter.joinable()) clipWriter.join();
  ++owedReplies[client];
  clipWriter = std::thread([this, client, output = clipOutput, asked = take.asked,
                            file = take.file, text = std::move(text), summary] {
    // Confined and atomic (output_path.h): a clip is never seen half written, and never
    // written through a symlink. Nothing may end this thread: the client gets a warning.
    std::string error;
    try {
      error = output->write_file(asked, text).message();
    } catch (const std::exception& e) {
      error = e.what();
      log("clip " + file.string() + ": " + error);
    }
    if (!error.empty()) {
      sink_reply(client, warning_line("", bml::WarningType::CannotCreateBehaviour,
                                      "clip " + file.string() + " not written (" + summary +
                                          "): " + error));
      return;
    }
    sink_reply(client, "<?vagus clip stop " + summary + " " + file.string() + "?>");
  });
}

}  // namespace vagus::server
