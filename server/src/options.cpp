#include "vagus/server/options.h"

#include <charconv>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <string_view>

#include "vagus/cli.h"
#include "vagus/server/token.h"

namespace vagus::server {
namespace {

std::optional<unsigned long long> parse_unsigned(std::string_view s) {
  unsigned long long v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

constexpr auto kHuge = std::numeric_limits<std::uint32_t>::max();

// What the options set besides the option structs themselves.
struct Extra {
  std::string renderSize;
  std::size_t maxClientsPerAddress = 0;
  double idleTimeout = 0;
  bool noRender = false, noHttp = false;
};

template <typename T>
CLI::Range range(T lo, T hi) {
  return CLI::Range(lo, hi);
}

// vagusd's whole command line, written onto `out` and `extra` as CLI11 parses it. The help is
// generated from it, with every default.
std::unique_ptr<CLI::App> make_app(CommandLine& out, Extra& extra) {
  DaemonOptions& d = out.daemon;
  LiveRenderOptions& r = out.render;
  auto app = std::make_unique<CLI::App>(
      "Vagus behaviour realizer daemon: BML 1.0 in, BML feedback out, one document after\n"
      "another on a TCP connection (see docs/DAEMON.md).",
      "vagusd");
  cli::configure(*app);
  CLI::App& a = *app;
  using Size = std::size_t;

  const std::string listen = "Listening";
  a.add_option("--bind", d.bindAddress, "address to listen on")->group(listen)->type_name("ADDR");
  a.add_option("--bml-port", d.bmlPort,
               "BML port, 0 picks a free one; prints bml-port=N once listening")
      ->check(range(0, 65535))->group(listen)->type_name("N");
  a.add_flag("--virtual-time", d.virtualTime, "clock moves only by <?vagus advance S?>")
      ->group(listen);
  a.add_option("--tick-rate", d.tickRate, "steps per second besides events, 0: events only")
      ->check(cli::finite_range(0.0, 1000.0))->group(listen)->type_name("HZ");
  a.add_option("--character", d.realizer.characterId, "characterId in feedback")
      ->check(cli::kNonEmpty)->group(listen)->type_name("ID");
  a.add_option("--avatar", out.avatar,
               "the head to load and draw: ict, builtin, a .glb/.gltf/.vrm file or a "
               "character pack folder (vagus-character import; default: the default "
               "character, docs/CHARACTERS.md)")
      ->check(cli::kNonEmpty)->group(listen)->type_name("HEAD");
  a.add_option("--seed", d.realizer.seed, "seed of blinks, saccades, particles")
      ->group(listen)->type_name("N");
  a.add_flag("--instant-physiology", d.realizer.instantPhysiology,
             "effectors follow the tones at once (tests)")
      ->group(listen);

  const std::string limits = "Limits";
  a.add_option("--max-document-bytes", d.maxDocumentBytes, "longest BML document")
      ->check(range(Size{64}, Size{1} << 30))->group(limits)->type_name("N");
  a.add_option("--max-behaviours-per-block", d.realizer.maxBehavioursPerBlock,
               "behaviours in one block")
      ->check(range(1u, kHuge))->group(limits)->type_name("N");
  a.add_option("--max-active-blocks", d.realizer.maxActiveBlocks,
               "blocks scheduled or running at once")
      ->check(range(1u, kHuge))->group(limits)->type_name("N");
  a.add_option("--max-clients", d.maxClients, "connections at once")
      ->check(range(Size{1}, Size{100000}))->group(limits)->type_name("N");
  a.add_option("--max-output-queue", d.maxOutputQueueBytes,
               "unread feedback bytes before a client is cut off")
      ->check(range(Size{1024}, Size{1} << 32))->group(limits)->type_name("BYTES");
  a.add_option("--max-input-queue", d.maxInputQueueBytes,
               "framed input waiting per client before its socket is no longer read")
      ->check(range(Size{1024}, Size{1} << 32))->group(limits)->type_name("BYTES");
  a.add_option("--max-total-input", d.maxTotalInputBytes, "the same across all clients")
      ->check(range(Size{1024}, Size{1} << 36))->group(limits)->type_name("BYTES");
  a.add_option("--max-blocks-per-client", d.maxBlocksPerClient,
               "one client's share of max-active-blocks, per peer address beyond loopback, per "
               "connection on loopback; 0: max-active-blocks/" +
                   std::to_string(kDefaultBlocksShareDivisor))
      ->check(range(0u, kHuge))->group(limits)->type_name("N");
  a.add_option("--max-clients-per-address", extra.maxClientsPerAddress,
               "connections from one address, 0: no cap (" +
                   std::to_string(kDefaultMaxClientsPerAddress) +
                   " on a non-loopback bind, none on loopback)")
      ->check(range(Size{0}, Size{100000}))->group(limits)->type_name("N")->default_str("");
  a.add_option("--idle-timeout", extra.idleTimeout,
               "close a connection silent for S seconds with no block running, 0: never (" +
                   cli::number_text(kDefaultIdleTimeout) +
                   " on a non-loopback bind, 0 on loopback)")
      ->check(cli::finite_range(0.0, 1e6))->group(limits)->type_name("S")->default_str("");
  a.add_option("--max-advance", d.maxAdvance, "longest single virtual-time advance")
      ->check(cli::finite_range(0.0, 1e6))->group(limits)->type_name("S");
  a.add_option("--shutdown-timeout", d.shutdownTimeout,
               "time clients get to read final feedback")
      ->check(cli::finite_range(0.0, 600.0))->group(limits)->type_name("S");

  const std::string expressions = "Expressions and clips (docs/EXPRESSIONS.md)";
  cli::repeatable(a.add_option("--expressions", d.realizer.expressionDirectories,
                               "user expression bundles (vg:emotion); repeatable, a later "
                               "directory wins a name"))
      ->check(cli::kNonEmpty)
      ->group(expressions)
      ->type_name("DIR");
  cli::repeatable(a.add_option("--clips", d.realizer.clipDirectories,
                               "key-frame clips (vg:animation); repeatable"))
      ->check(cli::kNonEmpty)
      ->group(expressions)
      ->type_name("DIR");
  a.add_option("--max-clip-seconds", d.maxClipSeconds, "longest <?vagus clip start PATH?> take")
      ->check(cli::finite_range(1.0, 86400.0))->group(expressions)->type_name("S");

  const std::string rendering = "Live rendering (the default character, drawn at the rate below)";
  a.add_flag("--no-render", extra.noRender, "no character, no GL; stills are refused")
      ->group(rendering);
  a.add_option("--render-size", extra.renderSize, "frame size, within 1x1..3840x2160")
      ->group(rendering)->type_name("WxH")
      ->default_str(std::to_string(r.width) + "x" + std::to_string(r.height));
  a.add_option("--render-fps", r.fps, "frames per second, 0: no rendering")
      ->check(cli::finite_range(0.0, kMaxRenderFps))->group(rendering)->type_name("FPS");
  a.add_flag("--window", r.window, "draw into a GLFW window instead of offscreen")
      ->group(rendering);
  a.add_option("--hair", r.hair, "scalp hair: short | none (the bald head)")
      ->check(CLI::IsMember({"none", "short"}))->group(rendering)->type_name("STYLE")
      ->default_str(r.hair);
  a.add_option("--hair-shells", r.hairShells, "layers of the hair: fewer are faster, more finer")
      ->check(CLI::Range(2, 64))->group(rendering)->type_name("N");
  a.add_option("--light", r.light, "light preset: studio | even")
      ->check(CLI::IsMember({"studio", "even"}))->group(rendering)->type_name("PRESET")
      ->default_str(r.light);
  a.add_option("--output-dir", r.outputDir, "where relative still, record and clip paths go")
      ->check(cli::kNonEmpty)->group(rendering)->type_name("DIR");
  a.add_option("--still-on-exit", r.stillOnExit,
               "a still (PNG + JSON sidecar) of the face at shutdown")
      ->check(cli::kNonEmpty)->group(rendering)->type_name("PATH");
  a.add_option("--max-pending-stills", r.maxPendingStills,
               "stills queued at once before refusing")
      ->check(range(Size{1}, Size{1024}))->group(rendering)->type_name("N");

  const std::string http =
      "HTTP (frames, status, POST /bml, WebSocket, the control panel; docs/HTTP.md)";
  a.add_option("--http-port", out.http.port,
               "HTTP port, 0 picks a free one; prints http-port=N once listening")
      ->check(range(0, 65535))->group(http)->type_name("N");
  a.add_flag("--no-http", extra.noHttp, "no HTTP server")->group(http);
  a.add_option("--web-root", out.http.webRoot,
               "the control panel's files (VAGUS_WEB_ROOT, else clients/web of the source tree)")
      ->check(cli::kNonEmpty)->group(http)->type_name("DIR");

  const std::string outputs =
      "Face outputs to other engines (docs/OUTPUTS.md; destinations only from here)";
  FaceOutputCommandLine& fo = out.faceOutputs;
  a.add_option("--livelink", fo.livelink,
               "send LiveLink Face packets (Unreal) over UDP to HOST, port 11111 unless given")
      ->check(cli::kNonEmpty)->group(outputs)->type_name("HOST[:PORT]");
  a.add_option("--livelink-fps", fo.livelinkFps, "LiveLink packets a second, 0: every tick")
      ->check(cli::finite_range(0.0, 1000.0))->group(outputs)->type_name("FPS");
  a.add_option("--livelink-subject", fo.livelinkSubject,
               "the LiveLink subject name (default: the character's)")
      ->check(cli::kNonEmpty)->group(outputs)->type_name("NAME");
  a.add_option("--vmc", fo.vmc,
               "send the VMC protocol (OSC over UDP: VSeeFace, Virtual Motion Capture) to HOST, "
               "port 39539 unless given")
      ->check(cli::kNonEmpty)->group(outputs)->type_name("HOST[:PORT]");
  a.add_option("--vmc-names", fo.vmcNames,
               "blend shape names: VRM 0.x presets, VRM 1.0 presets, or ARKit's")
      ->check(CLI::IsMember({"vrm0", "vrm1", "arkit"}))->group(outputs)->type_name("SET");
  a.add_option("--vmc-fps", fo.vmcFps, "VMC bundles a second, 0: every tick")
      ->check(cli::finite_range(0.0, 1000.0))->group(outputs)->type_name("FPS");

  const std::string recording = "Recording (docs/RECORDING.md)";
  a.add_option("--record", out.record,
               "record MP4 (video + speech audio) from start-up; finalized at shutdown")
      ->check(cli::kNonEmpty)->group(recording)->type_name("PATH");
  a.add_flag("--audio-out", out.audioOut, "play speech on the sound device (aplay; optional)")
      ->group(recording);
  a.add_option("--audio-player", out.audioPlayer, "the player program instead of aplay")
      ->check(cli::kNonEmpty)->group(recording)->type_name("CMD");

  const std::string trust = "Trust (docs/DAEMON.md, \"Token and protected mode\")";
  a.add_option("--token", d.token,
               "the BML port's first line must be <?vagus auth TOKEN?>, HTTP needs ?token= or a "
               "header; 'auto': a random one, printed with the panel URL. Left for local "
               "clients in $XDG_RUNTIME_DIR/vagus/token-PORT (or ~/.cache/vagus/). A --bind "
               "beyond loopback refuses to start without one")
      ->check(cli::kNonEmpty)->group(trust)->type_name("TOKEN");
  a.add_option("--token-file", out.tokenFile, "the token is the first line of PATH")
      ->check(cli::kNonEmpty)->group(trust)->type_name("PATH");
  cli::repeatable(a.add_option("--allow-host", out.http.allowHosts,
                               "an HTTP Host served besides loopback names; repeatable"))
      ->check(cli::kNonEmpty)
      ->group(trust)
      ->type_name("HOST");
  cli::repeatable(a.add_option("--allow-origin", out.http.allowOrigins,
                               "an Origin accepted on POST /bml and /ws besides the daemon's "
                               "own; repeatable"))
      ->check(cli::kNonEmpty)
      ->group(trust)
      ->type_name("ORIGIN");
  a.add_flag("--allow-foreign-stop", d.allowForeignStop,
             "clip stop and record stop may end another client's take")
      ->group(trust);

  // ---- BML over a message broker (docs/BROKER.md) ----
  const std::string broker = "Message broker (STOMP 1.2, ActiveMQ; docs/BROKER.md)";
  StompCommandLine& st = out.stomp;
  a.add_option("--stomp", st.broker,
               "take BML from and publish feedback to a STOMP broker at HOST, port " +
                   std::to_string(kDefaultStompPort) + " unless given; retried while absent")
      ->check(cli::kNonEmpty)->group(broker)->type_name("HOST[:PORT]");
  a.add_option("--stomp-request", st.requestTopic, "the topic BML requests arrive on")
      ->check(cli::kNonEmpty)->group(broker)->type_name("TOPIC");
  a.add_option("--stomp-feedback", st.feedbackTopic, "the topic feedback is published on")
      ->check(cli::kNonEmpty)->group(broker)->type_name("TOPIC");
  a.add_option("--stomp-vhmsg", st.vhmsgTopic,
               "also take VHMsg vrSpeak messages from this topic (e.g. DEFAULT_SCOPE)")
      ->check(cli::kNonEmpty)->group(broker)->type_name("TOPIC");
  a.add_option("--stomp-login", st.login, "the broker login (no passcode)")
      ->check(cli::kNonEmpty)->group(broker)->type_name("USER");
  a.add_option("--stomp-login-file", st.loginFile,
               "the broker login on the first line of PATH, its passcode on the second")
      ->check(cli::kNonEmpty)->group(broker)->type_name("PATH");
  a.add_flag("--stomp-allow-instructions", st.allowInstructions,
             "perform <?vagus ...?> instructions that arrive from the broker (refused unless "
             "given)")
      ->group(broker);

  a.add_flag("--log-connections", d.logConnections, "one stderr line per connect/disconnect")
      ->group("Other");
  return app;
}

// A name that goes into a STOMP header unescaped (CONNECT) or as a destination: printable,
// bounded.
bool stomp_name_ok(std::string_view v) {
  if (v.size() > kMaxStompNameBytes) return false;
  for (char c : v)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  return true;
}

// Settles --stomp*: the host and port, the credentials file, the names. "" or what is wrong.
std::string settle_stomp(StompCommandLine& st) {
  if (st.broker.empty()) return {};
  std::string_view b = st.broker, host = b, port;
  if (b.front() == '[') {
    auto close = b.find(']');
    if (close == std::string_view::npos) return "--stomp: unclosed '[' in '" + st.broker + "'";
    host = b.substr(1, close - 1);
    if (close + 1 < b.size()) {
      if (b[close + 1] != ':') return "--stomp: expected [IPV6]:PORT, got '" + st.broker + "'";
      port = b.substr(close + 2);
    }
  } else if (auto colon = b.rfind(':'); colon != std::string_view::npos) {
    host = b.substr(0, colon);
    port = b.substr(colon + 1);
  }
  if (host.empty() || !stomp_name_ok(host)) return "--stomp: no host in '" + st.broker + "'";
  st.host.assign(host);
  if (!port.empty() || b.back() == ':') {
    auto p = parse_unsigned(port);
    if (!p || *p < 1 || *p > 65535)
      return "--stomp: port must be within 1..65535, got '" + std::string(port) + "'";
    st.port = static_cast<std::uint16_t>(*p);
  }
  if (!st.loginFile.empty()) {
    if (!st.login.empty()) return "give --stomp-login or --stomp-login-file, not both";
    std::ifstream f(st.loginFile, std::ios::binary);
    if (!f) return "--stomp-login-file: cannot read " + st.loginFile;
    // Two short lines: read at most what two names and their ends take.
    std::string text(2 * kMaxStompNameBytes + 4, '\0');
    f.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(f.gcount()));
    auto nl = text.find('\n');
    st.login = text.substr(0, nl);
    st.passcode = nl == std::string::npos ? "" : text.substr(nl + 1);
    if (auto end = st.passcode.find('\n'); end != std::string::npos) st.passcode.resize(end);
    for (std::string* v : {&st.login, &st.passcode})
      if (!v->empty() && v->back() == '\r') v->pop_back();
    if (st.login.empty()) return "--stomp-login-file: the first line (the login) is empty";
  }
  if (!stomp_name_ok(st.login) || !stomp_name_ok(st.passcode))
    return "--stomp-login: control characters or over " + std::to_string(kMaxStompNameBytes) +
           " bytes";
  for (const std::string* t : {&st.requestTopic, &st.feedbackTopic, &st.vhmsgTopic})
    if (!stomp_name_ok(*t))
      return "--stomp topics: control characters or over " +
             std::to_string(kMaxStompNameBytes) + " bytes in '" + *t + "'";
  if (st.requestTopic == st.feedbackTopic)
    return "--stomp-request and --stomp-feedback must differ (feedback would be read as "
           "requests)";
  return {};
}

}  // namespace

std::string daemon_usage() {
  CommandLine cl;
  Extra extra;
  return make_app(cl, extra)->help();
}

CommandLineResult parse_command_line(int argc, const char* const* argv, CommandLine& out) {
  Extra extra;
  auto app = make_app(out, extra);
  switch (cli::parse(*app, argc, argv, out.message)) {
    case cli::Parsed::Help: return CommandLineResult::Help;
    case cli::Parsed::Version: return CommandLineResult::Version;
    case cli::Parsed::Error: return CommandLineResult::Error;
    case cli::Parsed::Run: break;
  }
  DaemonOptions& d = out.daemon;
  LiveRenderOptions& r = out.render;
  out.characterGiven = app->count("--character") > 0;
  if (app->count("--max-clients-per-address")) d.maxClientsPerAddress = extra.maxClientsPerAddress;
  if (app->count("--idle-timeout")) d.idleTimeout = extra.idleTimeout;
  if (extra.noRender) r.enabled = false;
  if (extra.noHttp) out.http.enabled = false;
  if (app->count("--output-dir")) d.outputDir = r.outputDir;
  if (!extra.renderSize.empty()) {
    const std::string_view v = extra.renderSize;
    const auto x = v.find('x');
    auto w = x == std::string_view::npos ? std::nullopt : parse_unsigned(v.substr(0, x));
    auto h = x == std::string_view::npos ? std::nullopt : parse_unsigned(v.substr(x + 1));
    if (!w || !h || *w < 1 || *h < 1 || *w > 3840 || *h > 2160) {
      out.message = "--render-size: expected WxH within 1x1..3840x2160, got '" +
                    extra.renderSize + "'";
      return CommandLineResult::Error;
    }
    r.width = static_cast<int>(*w);
    r.height = static_cast<int>(*h);
  }
  if (r.fps == 0.0) r.enabled = false;
  if (!out.tokenFile.empty()) {
    if (!d.token.empty()) {
      out.message = "give --token or --token-file, not both";
      return CommandLineResult::Error;
    }
    std::string error;
    d.token = read_token_file(out.tokenFile, &error);
    if (d.token.empty()) {
      out.message = "--token-file: " + error;
      return CommandLineResult::Error;
    }
  } else if (d.token == kAutoToken) {
    d.token = generate_token();
    out.tokenGenerated = true;
    if (d.token.empty()) {
      out.message = "--token auto: cannot read /dev/urandom";
      return CommandLineResult::Error;
    }
  } else if (!d.token.empty()) {
    if (Status s = check_token(d.token); !s.ok()) {
      out.message = "--token: " + s.message();
      return CommandLineResult::Error;
    }
  }
  if (std::string why = settle_stomp(out.stomp); !why.empty()) {
    out.message = why;
    return CommandLineResult::Error;
  }
  if (d.token.empty() && !is_loopback_address(d.bindAddress)) {
    out.message = protected_mode_refusal(d.bindAddress);
    return CommandLineResult::Error;
  }
  return CommandLineResult::Run;
}

}  // namespace vagus::server
