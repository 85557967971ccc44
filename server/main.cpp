// vagusd: the Vagus behaviour realizer daemon. See docs/DAEMON.md and docs/HTTP.md.
#include "vagus_paths.h"  // generated: where the tree lies
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include <nlohmann/json.hpp>

#include "vagus/asio.h"
#include "vagus/character_io.h"
#include "vagus/character_pack.h"
#include "vagus/http/http_server.h"
#include "vagus/http/live_frame.h"
#include "vagus/outputs/face_output_sink.h"
#include "vagus/outputs/livelink.h"
#include "vagus/outputs/vmc.h"
#include "vagus/server/daemon.h"
#include "vagus/server/options.h"
#include "vagus/server/audio_out_sink.h"
#include "vagus/server/record_sink.h"
#include "vagus/server/render_sink.h"
#include "vagus/server/speech_stream_sink.h"
#include "vagus/server/state_tap.h"
#include "vagus/server/token.h"
#include "vagus/stomp/bridge.h"

namespace {

void log_lines(const std::string& text) {
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);)
    if (!line.empty()) std::fprintf(stderr, "vagusd: %s\n", line.c_str());
}

std::string web_root(const vagus::server::HttpCommandLine& http) {
  if (!http.webRoot.empty()) return http.webRoot;
  if (const char* env = std::getenv("VAGUS_WEB_ROOT"); env && *env) return env;
  return VAGUS_DEFAULT_WEB_ROOT;
}

// The face outputs the command line names (docs/OUTPUTS.md): "" with `sink` set (or left
// empty when none is asked for), or why one cannot start.
std::string make_face_outputs(const vagus::server::CommandLine& cl,
                              std::shared_ptr<vagus::outputs::FaceOutputSink>& sink) {
  namespace vo = vagus::outputs;
  const vagus::server::FaceOutputCommandLine& fo = cl.faceOutputs;
  std::vector<std::unique_ptr<vo::FaceOutput>> outs;
  std::string error;
  try {
    if (!fo.livelink.empty()) {
      auto to = vo::parse_host_port(fo.livelink, vo::kDefaultLiveLinkPort, &error);
      if (!to) return "--livelink " + error;
      // The frame times count frames at the rate the packets come.
      const double tick = cl.daemon.tickRate;
      const double rate = fo.livelinkFps > 0 ? fo.livelinkFps
                          : tick > 0         ? tick
                                             : vagus::server::kDefaultTickRate;
      const std::string subject =
          fo.livelinkSubject.empty() ? cl.daemon.realizer.characterId : fo.livelinkSubject;
      outs.push_back(
          std::make_unique<vo::LiveLinkOutput>(*to, rate, fo.livelinkFps, subject, "vagusd"));
    }
    if (!fo.vmc.empty()) {
      auto to = vo::parse_host_port(fo.vmc, vo::kDefaultVmcPort, &error);
      if (!to) return "--vmc " + error;
      const auto names = vo::parse_vmc_names(fo.vmcNames);
      if (!names) return "--vmc-names: expected vrm0, vrm1 or arkit";
      outs.push_back(std::make_unique<vo::VmcOutput>(*to, *names, fo.vmcFps));
    }
  } catch (const std::exception& e) {
    return e.what();
  }
  if (outs.empty()) return {};
  for (const auto& o : outs)
    std::fprintf(stderr, "vagusd: face output %s to %s\n", o->name().c_str(),
                 o->destination().c_str());
  sink = std::make_shared<vo::FaceOutputSink>(std::move(outs));
  if (!sink->mapping_error().empty())
    log_lines("face outputs send no shapes: " + sink->mapping_error());
  return {};
}

nlohmann::json face_outputs_json(const vagus::outputs::FaceOutputSink* sink) {
  if (!sink) return nullptr;
  const auto s = sink->stats();
  nlohmann::json j = {{"frames", s.frames},
                      {"dropped", s.dropped},
                      {"errors", s.errors},
                      {"queueFrames", vagus::outputs::kFaceOutputQueueFrames},
                      {"channelTableVersion", vagus::kFaceChannelTableVersion},
                      {"outputs", nlohmann::json::array()}};
  for (const auto& o : s.outputs)
    j["outputs"].push_back({{"name", o.name},
                            {"destination", o.destination},
                            {"sent", o.sent},
                            {"sendErrors", o.sendErrors}});
  return j;
}

// HTTP and WebSocket on an I/O thread of their own, beside the BML I/O thread: unmasking a
// flood of pings or framing large uploads there cannot delay the BML clients' feedback. Every
// hook HttpServer calls posts to the daemon's I/O thread or reads atomics and locked state,
// and the feedback it gets back is posted onto this thread (connection.h, bml_post.cpp).
class HttpThread {
 public:
  HttpThread() : work_(asio::make_work_guard(io_)) {}
  ~HttpThread() { join(); }
  HttpThread(const HttpThread&) = delete;
  HttpThread& operator=(const HttpThread&) = delete;

  asio::io_context& io() { return io_; }
  void start() {
    thread_ = std::thread([this] {
      // No thread may die on input: a handler that throws is logged and the loop goes on.
      for (;;) {
        try {
          io_.run();
          return;
        } catch (const std::exception& e) {
          std::fprintf(stderr, "vagusd: HTTP handler failed: %s\n", e.what());
        } catch (...) {
          std::fprintf(stderr, "vagusd: HTTP handler failed\n");
        }
      }
    });
  }
  // Runs `f` on the HTTP thread (the server's stop() touches its connections there).
  template <typename F>
  void post(F f) { asio::post(io_, std::move(f)); }
  // Lets the loop end once the closing connections are done, and gives it kStopGrace.
  void join() {
    if (!thread_.joinable()) return;
    work_.reset();
    const auto deadline = std::chrono::steady_clock::now() + kStopGrace;
    while (!io_.stopped() && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    io_.stop();
    thread_.join();
  }

 private:
  static constexpr std::chrono::milliseconds kStopGrace{1000};
  asio::io_context io_;
  asio::executor_work_guard<asio::io_context::executor_type> work_;
  std::thread thread_;
};

}  // namespace

int main(int argc, char** argv) {
  vagus::server::CommandLine cl;
  switch (vagus::server::parse_command_line(argc, argv, cl)) {
    case vagus::server::CommandLineResult::Help:
    case vagus::server::CommandLineResult::Version:
      std::fputs(cl.message.c_str(), stdout);
      return 0;
    case vagus::server::CommandLineResult::Error:
      std::fprintf(stderr, "vagusd: %s\n", cl.message.c_str());
      return 2;
    case vagus::server::CommandLineResult::Run: break;
  }
  // A peer that vanishes must cost an error code on write, not the process.
  std::signal(SIGPIPE, SIG_IGN);

  // The character is loaded whether or not the daemon renders, before the realizer exists:
  // feedback names it (characterId, unless --character says otherwise) and gaze aims from its
  // eye centres, so feedback is the same with and without --no-render.
  std::string loadLog;
  std::shared_ptr<const vagus::Character> character;
  if (cl.avatar.empty()) {
    character = std::make_shared<const vagus::Character>(vagus::load_default_character(&loadLog));
  } else if (vagus::character_source_kind(cl.avatar) == vagus::CharacterSourceKind::Pack) {
    auto pack = vagus::load_character_pack(cl.avatar, &loadLog);
    if (!pack) {
      std::fprintf(stderr, "vagusd: --avatar %s cannot be loaded: %s\n", cl.avatar.c_str(),
                   loadLog.c_str());
      return 2;
    }
    if (pack->cameraTarget) {
      cl.render.haveCameraTarget = true;
      for (int i = 0; i < 3; ++i) cl.render.cameraTarget[i] = (*pack->cameraTarget)[i];
    }
    if (pack->cameraDistance) cl.render.cameraDistance = *pack->cameraDistance;
    character = std::make_shared<const vagus::Character>(std::move(pack->character));
  } else if (auto loaded = vagus::load_character(cl.avatar, &loadLog)) {
    character = std::make_shared<const vagus::Character>(std::move(*loaded));
  } else {
    // Asked for by name: a head that cannot be loaded stops the start, with the reason.
    std::fprintf(stderr, "vagusd: --avatar %s cannot be loaded: %s\n", cl.avatar.c_str(),
                 loadLog.c_str());
    return 2;
  }
  log_lines(loadLog);
  std::fprintf(stderr, "vagusd: character '%s' from %s\n", character->name.c_str(),
               character->source.c_str());
  if (!cl.characterGiven) cl.daemon.realizer.characterId = character->name;
  const vagus::CharacterSourceKind characterKind = vagus::character_source_kind(cl.avatar);
  // What the rig can show on this character: a block asking for more is told, once.
  {
    std::string rigLog;
    if (auto mapping = vagus::default_au_mapping(*character, &rigLog)) {
      cl.daemon.realizer.capabilities = vagus::character_capabilities(*character, *mapping);
      cl.daemon.realizer.capabilities->character = cl.daemon.realizer.characterId;
    }
    log_lines(rigLog);
  }
  cl.daemon.realizer.leftEyeCentre =
      vagus::Vec3f{character->leftEye.centre.x, character->leftEye.centre.y,
                   character->leftEye.centre.z};
  cl.daemon.realizer.rightEyeCentre =
      vagus::Vec3f{character->rightEye.centre.x, character->rightEye.centre.y,
                   character->rightEye.centre.z};

  std::shared_ptr<vagus::outputs::FaceOutputSink> faceOutputs;
  if (std::string why = make_face_outputs(cl, faceOutputs); !why.empty()) {
    std::fprintf(stderr, "vagusd: %s\n", why.c_str());
    return 2;
  }

  std::shared_ptr<vagus::server::RenderSink> sink;
  if (cl.render.enabled) sink = std::make_shared<vagus::server::RenderSink>(cl.render, character);
  auto stateTap = std::make_shared<vagus::server::StateTap>();
  // The recorder takes the live frames, so it exists only with the renderer; without one,
  // <?vagus record ...?> is answered with a warning that says so.
  std::shared_ptr<vagus::server::RecordSink> recorder;
  if (sink) {
    vagus::server::RecordOptions ro;
    ro.outputDir = cl.render.outputDir;
    ro.width = cl.render.width;
    ro.height = cl.render.height;
    if (cl.render.fps > 0) ro.fps = cl.render.fps;
    ro.recordPath = cl.record;
    ro.allowForeignStop = cl.daemon.allowForeignStop;
    recorder = std::make_shared<vagus::server::RecordSink>(ro);
  } else if (!cl.record.empty()) {
    std::fprintf(stderr, "vagusd: --record needs live rendering, which --no-render turns off\n");
    return 2;
  }

  vagus::server::Daemon daemon(cl.daemon);
  daemon.add_tick_sink(stateTap);
  if (faceOutputs) daemon.add_tick_sink(faceOutputs);
  vagus::http::LatestFrame latestFrame;  // GET /frame.png and /frame.jpg
  HttpThread httpThread;
  std::unique_ptr<vagus::http::HttpServer> http;
  // On every way out, the HTTP thread ends before the server it runs is destroyed.
  struct JoinFirst {
    HttpThread& thread;
    ~JoinFirst() { thread.join(); }
  } joinFirst{httpThread};
  if (cl.http.enabled) {
    vagus::http::HttpHooks hooks;
    hooks.latest_frame = [&latestFrame] { return latestFrame.get(); };
    hooks.perform_bml = [&daemon](std::string xml, std::string owner,
                                  vagus::http::FeedbackCallback cb) {
      daemon.submit(
          std::move(xml),
          [cb = std::move(cb)](std::vector<std::string> lines, bool done) {
            cb(std::move(lines), done);
          },
          std::move(owner));
    };
    hooks.owner_gone = [&daemon](std::string owner) { daemon.owner_gone(std::move(owner)); };
    hooks.status_json = [&daemon, &sink, &character, characterKind, faceOutputs] {
      auto d = daemon.stats();
      nlohmann::json j = {{"version", VAGUS_VERSION},
                          {"character", character->name},
                          {"characterSource", character->source},
                          {"characterKind", vagus::character_source_kind_name(characterKind)},
                          {"time", d.time},
                          {"virtualTime", daemon.options().virtualTime},
                          {"clients", d.clients},
                          {"activeBlocks", d.activeBlocks},
                          {"preparing", d.preparing},
                          {"connections", d.connections},
                          {"refusedConnections", d.refusedConnections},
                          {"documents", d.documents},
                          {"feedbackLines", d.feedbackLines},
                          {"droppedLines", d.droppedLines},
                          {"slowClients", d.slowClients},
                          {"pausedReads", d.pausedReads},
                          {"refusedAuth", d.refusedAuth},
                          {"idleClosed", d.idleClosed},
                          {"quotaRefused", d.quotaRefused},
                          {"ticks", d.ticks}};
      if (sink) {
        auto r = sink->stats();
        j["render"] = {{"ready", r.ready},         {"error", r.error},
                       {"device", r.device},       {"fps", r.fps},
                       {"framesDrawn", r.framesDrawn}, {"framesDropped", r.framesDropped},
                       {"framesResent", r.framesResent},
                       {"lastDrawMs", r.lastDrawMs}, {"stillsWritten", r.stillsWritten},
                       {"stillsFailed", r.stillsFailed}, {"startupSeconds", r.startupSeconds},
                       {"width", sink->options().width}, {"height", sink->options().height}};
      } else {
        j["render"] = nullptr;
      }
      j["faceOutputs"] = face_outputs_json(faceOutputs.get());
      return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    };
    hooks.state_json = [stateTap] { return stateTap->latest(); };
    vagus::http::HttpOptions options;
    options.bind = cl.daemon.bindAddress;
    options.port = cl.http.port;
    options.web_root = web_root(cl.http);
    options.token = cl.daemon.token;
    options.allow_hosts = cl.http.allowHosts;
    options.allow_origins = cl.http.allowOrigins;
    try {
      http = std::make_unique<vagus::http::HttpServer>(httpThread.io(), std::move(hooks), options);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "vagusd: cannot listen for HTTP on %s:%u: %s\n",
                   options.bind.c_str(), options.port, e.what());
      return 2;
    }
    httpThread.start();
    daemon.on_shutdown([&http, &httpThread] { httpThread.post([&http] { http->stop(); }); });
    // Speech audio for /stream.audio and /ws?audio=1, as it is heard (interruptions cut it).
    daemon.add_tick_sink(std::make_shared<vagus::server::SpeechStreamSink>(
        [&http](const vagus::server::SpeechChunk& c) {
          vagus::http::HttpAudioChunk chunk;
          chunk.sampleRate = c.sampleRate;
          chunk.start = c.start;
          chunk.samples = c.samples;
          http->publish_audio(chunk);
        }));
  }

  if (sink) {
    // One frame, one buffer: the recorder's queue, the viewers' queues, the JPEG encoder and
    // the latest-frame slot all hold the renderer's read-back itself (docs/HTTP.md).
    sink->set_frame_listener([&latestFrame, &http, recorder](
                                 const std::shared_ptr<const vagus::Image>& frame, double time) {
      if (recorder) recorder->on_frame(frame, time);
      if (!http) return;  // without HTTP nobody asks for the latest frame
      auto shared = vagus::http::share_frame(frame, time);
      http->publish(*shared);
      latestFrame.set(std::move(shared));
    });
    // A renderer that cannot start is logged; feedback is served regardless.
    static_cast<void>(sink->open());
    daemon.add_tick_sink(sink);
    daemon.add_tick_sink(recorder);  // after the renderer: it stops once the last frame is drawn
  }
  if (cl.audioOut) {
    vagus::media::AudioOutOptions ao;
    ao.enabled = true;
    if (!cl.audioPlayer.empty()) ao.player = cl.audioPlayer;
    daemon.add_tick_sink(std::make_shared<vagus::server::AudioOutSink>(ao));
  }
  // BML over a message broker (docs/BROKER.md): a client of the daemon like a TCP connection,
  // on its I/O thread; a broker that is absent is retried and logged, nothing else stops.
  std::shared_ptr<vagus::stomp::StompBridge> stomp;
  if (!cl.stomp.broker.empty()) {
    vagus::stomp::BridgeOptions so;
    so.client.host = cl.stomp.host;
    so.client.port = cl.stomp.port;
    so.client.login = cl.stomp.login;
    so.client.passcode = cl.stomp.passcode;
    so.requestTopic = cl.stomp.requestTopic;
    so.feedbackTopic = cl.stomp.feedbackTopic;
    so.vhmsgTopic = cl.stomp.vhmsgTopic;
    so.allowInstructions = cl.stomp.allowInstructions;
    so.maxDocumentBytes = cl.daemon.maxDocumentBytes;
    stomp = std::make_shared<vagus::stomp::StompBridge>(
        daemon.io_context(), so,
        [&daemon](std::string text, vagus::server::ExternalCallback cb, std::string owner) {
          daemon.submit(std::move(text), std::move(cb), std::move(owner));
        });
    stomp->start();
    daemon.on_shutdown([stomp] { stomp->stop(); });
    std::fprintf(stderr, "vagusd: BML over STOMP from %s:%u (%s -> %s)%s\n",
                 cl.stomp.host.c_str(), cl.stomp.port, cl.stomp.requestTopic.c_str(),
                 cl.stomp.feedbackTopic.c_str(),
                 cl.stomp.allowInstructions ? ", instructions allowed" : "");
  }
  if (vagus::Status listening = daemon.listen(); !listening.ok()) {
    std::fprintf(stderr, "vagusd: %s\n", listening.message().c_str());
    return 2;
  }
  std::fprintf(stderr, "vagusd: listening on %s:%u (%s time, character '%s', rendering %s)\n",
               cl.daemon.bindAddress.c_str(), daemon.bml_port(),
               cl.daemon.virtualTime ? "virtual" : "real", cl.daemon.realizer.characterId.c_str(),
               sink ? "on" : "off");
  if (!vagus::server::is_loopback_address(cl.daemon.bindAddress)) {
    std::fprintf(stderr,
                 "vagusd: ************************************************************\n"
                 "vagusd: WARNING: listening on %s, beyond loopback. Anyone who can reach\n"
                 "vagusd: this address and holds the token can drive the daemon and write\n"
                 "vagusd: stills, clips and recordings under %s. The token is not\n"
                 "vagusd: encrypted on the wire: use a trusted network or a tunnel.\n"
                 "vagusd: ************************************************************\n",
                 cl.daemon.bindAddress.c_str(), cl.render.outputDir.c_str());
  }
  if (!cl.daemon.token.empty()) {
    const std::string file = daemon.token_file();
    std::fprintf(stderr, "vagusd: token in force%s%s%s\n",
                 cl.tokenGenerated ? " (generated)" : "", file.empty() ? "" : "; clients read it from ",
                 file.c_str());
  }
  if (http) {
    // Jupyter's way: the URL to open carries the token, so the panel works from a click.
    const std::string query = cl.daemon.token.empty() ? "" : "?token=" + cl.daemon.token;
    std::fprintf(stderr, "vagusd: HTTP on http://%s:%u/%s (panel from %s)\n",
                 cl.daemon.bindAddress.c_str(), http->port(), query.c_str(),
                 web_root(cl.http).c_str());
  }
  // Machine-readable, flushed: scripts and tests started with port 0 read them.
  std::printf("bml-port=%u\n", daemon.bml_port());
  if (http) std::printf("http-port=%u\n", http->port());
  std::fflush(stdout);
  int rc = daemon.run();
  // The shutdown hook has posted the HTTP server's stop; its thread ends before `http` goes.
  if (http) httpThread.join();
  if (sink) {
    auto s = sink->stats();
    std::fprintf(stderr, "vagusd: rendered %llu frames (%llu dropped), %llu stills\n",
                 static_cast<unsigned long long>(s.framesDrawn),
                 static_cast<unsigned long long>(s.framesDropped),
                 static_cast<unsigned long long>(s.stillsWritten));
  }
  std::fprintf(stderr, "vagusd: stopped\n");
  return rc;
}
