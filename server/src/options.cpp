#include "vagus/server/options.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string_view>

#include "vagus/server/token.h"

namespace vagus::server {
namespace {

std::optional<unsigned long long> parse_unsigned(std::string_view s) {
  unsigned long long v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || s.empty()) return std::nullopt;
  return v;
}

std::optional<double> parse_double(const std::string& s) {
  if (s.empty()) return std::nullopt;
  char* end = nullptr;
  double v = std::strtod(s.c_str(), &end);
  if (*end != '\0' || !std::isfinite(v)) return std::nullopt;
  return v;
}

}  // namespace

std::string daemon_usage() {
  DaemonOptions d;
  LiveRenderOptions r;
  RealizerOptions ro;
  auto num = [](double v) {
    std::string s = std::to_string(v);
    while (s.size() > 1 && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  return "usage: vagusd [options]\n"
         "Vagus behaviour realizer daemon: BML 1.0 in, BML feedback out, one document after\n"
         "another on a TCP connection (see docs/DAEMON.md).\n\n"
         "  --bind ADDR                  address to listen on (" + d.bindAddress + ")\n"
         "  --bml-port N                 BML port, 0 picks a free one (" +
         std::to_string(d.bmlPort) + "); prints bml-port=N once listening\n"
         "  --virtual-time               clock moves only by <?vagus advance S?>\n"
         "  --tick-rate HZ               steps per second besides events, 0: events only (" +
         num(d.tickRate) + ")\n"
         "  --character ID               characterId in feedback (" + d.realizer.characterId +
         ")\n"
         "  --seed N                     seed of blinks, saccades, particles (" +
         std::to_string(d.realizer.seed) + ")\n"
         "  --instant-physiology         effectors follow the tones at once (tests)\n"
         "limits:\n"
         "  --max-document-bytes N       longest BML document (" +
         std::to_string(d.maxDocumentBytes) + ")\n"
         "  --max-behaviours-per-block N behaviours in one block (" +
         std::to_string(d.realizer.maxBehavioursPerBlock) + ")\n"
         "  --max-active-blocks N        blocks scheduled or running at once (" +
         std::to_string(d.realizer.maxActiveBlocks) + ")\n"
         "  --max-clients N              connections at once (" + std::to_string(d.maxClients) +
         ")\n"
         "  --max-output-queue BYTES     unread feedback bytes before a client is cut off (" +
         std::to_string(d.maxOutputQueueBytes) + ")\n"
         "  --max-input-queue BYTES      framed input waiting per client before its socket is\n"
         "                               no longer read (" + std::to_string(d.maxInputQueueBytes) + ")\n"
         "  --max-total-input BYTES      the same across all clients (" +
         std::to_string(d.maxTotalInputBytes) + ")\n"
         "  --max-blocks-per-client N    one client's share of max-active-blocks, per peer\n"
         "                               address beyond loopback, per connection on loopback\n"
         "                               (0: max-active-blocks/" +
         std::to_string(kDefaultBlocksShareDivisor) + " = " +
         std::to_string(ro.maxActiveBlocks / kDefaultBlocksShareDivisor) + ")\n"
         "  --max-clients-per-address N  connections from one address, 0: no cap (" +
         std::to_string(kDefaultMaxClientsPerAddress) + " on a\n"
         "                               non-loopback bind, none on loopback)\n"
         "  --idle-timeout S             close a connection silent for S seconds with no block\n"
         "                               running, 0: never (" + num(kDefaultIdleTimeout) +
         " on a non-loopback bind, 0 on loopback)\n"
         "  --max-advance S              longest single virtual-time advance (" +
         num(d.maxAdvance) + ")\n"
         "  --shutdown-timeout S         time clients get to read final feedback (" +
         num(d.shutdownTimeout) + ")\n"
         "expressions and clips (docs/EXPRESSIONS.md):\n"
         "  --expressions DIR            user expression bundles (vg:emotion); repeatable,\n"
         "                               a later directory wins a name\n"
         "  --clips DIR                  key-frame clips (vg:animation); repeatable\n"
         "  --max-clip-seconds S         longest <?vagus clip start PATH?> take (" +
         num(d.maxClipSeconds) + ")\n"
         "live rendering (the default character, drawn at the rate below):\n"
         "  --no-render                  no character, no GL; stills are refused\n"
         "  --render-size WxH            frame size (" + std::to_string(r.width) + "x" +
         std::to_string(r.height) + ")\n"
         "  --render-fps FPS             frames per second, 0: no rendering (" + num(r.fps) +
         ")\n"
         "  --window                     draw into a GLFW window instead of offscreen\n"
         "  --output-dir DIR             where relative still, record and clip paths go (" +
         r.outputDir + ")\n"
         "  --still-on-exit PATH         a still (PNG + JSON sidecar) of the face at shutdown\n"
         "  --max-pending-stills N       stills queued at once before refusing (" +
         std::to_string(r.maxPendingStills) + ")\n"
         "HTTP (frames, status, POST /bml, WebSocket, the control panel; docs/HTTP.md):\n"
         "  --http-port N                HTTP port, 0 picks a free one (" +
         std::to_string(kDefaultHttpPort) + "); prints http-port=N once listening\n"
         "  --no-http                    no HTTP server\n"
         "  --web-root DIR               the control panel's files (VAGUS_WEB_ROOT, else\n"
         "                               clients/web of the source tree)\n"
         "recording (docs/RECORDING.md):\n"
         "  --record PATH                record MP4 (video + speech audio) from start-up;\n"
         "                               finalized at shutdown\n"
         "  --audio-out                  play speech on the sound device (aplay; optional)\n"
         "  --audio-player CMD           the player program instead of aplay\n"
         "trust (docs/DAEMON.md, \"Token and protected mode\"):\n"
         "  --token TOKEN                the BML port's first line must be <?vagus auth TOKEN?>,\n"
         "                               HTTP needs ?token= or a header; 'auto': a random one,\n"
         "                               printed with the panel URL. Left for local clients in\n"
         "                               $XDG_RUNTIME_DIR/vagus/token-PORT (or ~/.cache/vagus/)\n"
         "  --token-file PATH            the token is the first line of PATH\n"
         "                               A --bind beyond loopback refuses to start without one.\n"
         "  --allow-host HOST            an HTTP Host served besides loopback names; repeatable\n"
         "  --allow-origin ORIGIN        an Origin accepted on POST /bml and /ws besides the\n"
         "                               daemon's own; repeatable\n"
         "  --allow-foreign-stop         clip stop and record stop may end another client's take\n"
         "other:\n"
         "  --log-connections            one stderr line per connect/disconnect\n"
         "  --help, --version\n";
}

CommandLineResult parse_command_line(int argc, const char* const* argv, CommandLine& out) {
  DaemonOptions& d = out.daemon;
  LiveRenderOptions& r = out.render;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool hasValue = false;
    if (auto eq = arg.find('='); arg.starts_with("--") && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      hasValue = true;
    }
    auto flag = [&](bool& target) {
      if (hasValue) {
        out.message = arg + " takes no value";
        return false;
      }
      target = true;
      return true;
    };
    auto need = [&]() -> bool {
      if (hasValue) return true;
      if (i + 1 >= argc) {
        out.message = arg + " needs a value";
        return false;
      }
      value = argv[++i];
      return true;
    };
    auto count = [&](auto& target, unsigned long long lo, unsigned long long hi) {
      if (!need()) return false;
      auto v = parse_unsigned(value);
      if (!v || *v < lo || *v > hi) {
        out.message = arg + ": expected an integer in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "], got '" + value + "'";
        return false;
      }
      target = static_cast<std::remove_reference_t<decltype(target)>>(*v);
      return true;
    };
    auto seconds = [&](double& target, double lo, double hi) {
      if (!need()) return false;
      auto v = parse_double(value);
      if (!v || *v < lo || *v > hi) {
        out.message = arg + ": expected a number in [" + std::to_string(lo) + ", " +
                      std::to_string(hi) + "], got '" + value + "'";
        return false;
      }
      target = *v;
      return true;
    };
    constexpr auto kHuge = std::numeric_limits<std::uint32_t>::max();
    bool ok = true;
    if (arg == "--help" || arg == "-h") {
      out.message = daemon_usage();
      return CommandLineResult::Help;
    } else if (arg == "--version") {
      out.message = std::string("vagusd ") + VAGUS_VERSION + "\n";
      return CommandLineResult::Version;
    } else if (arg == "--bind") {
      ok = need();
      d.bindAddress = value;
    } else if (arg == "--bml-port") {
      ok = count(d.bmlPort, 0, 65535);
    } else if (arg == "--virtual-time") {
      ok = flag(d.virtualTime);
    } else if (arg == "--tick-rate") {
      ok = seconds(d.tickRate, 0.0, 1000.0);
    } else if (arg == "--character") {
      ok = need();
      d.realizer.characterId = value;
      out.characterGiven = true;
      if (ok && value.empty()) ok = false, out.message = "--character needs a non-empty id";
    } else if (arg == "--seed") {
      ok = count(d.realizer.seed, 0, std::numeric_limits<std::uint64_t>::max());
    } else if (arg == "--instant-physiology") {
      ok = flag(d.realizer.instantPhysiology);
    } else if (arg == "--max-document-bytes") {
      ok = count(d.maxDocumentBytes, 64, std::size_t{1} << 30);
    } else if (arg == "--max-behaviours-per-block") {
      ok = count(d.realizer.maxBehavioursPerBlock, 1, kHuge);
    } else if (arg == "--max-active-blocks") {
      ok = count(d.realizer.maxActiveBlocks, 1, kHuge);
    } else if (arg == "--max-clients") {
      ok = count(d.maxClients, 1, 100000);
    } else if (arg == "--max-output-queue") {
      ok = count(d.maxOutputQueueBytes, 1024, std::size_t{1} << 32);
    } else if (arg == "--max-advance") {
      ok = seconds(d.maxAdvance, 0.0, 1e6);
    } else if (arg == "--shutdown-timeout") {
      ok = seconds(d.shutdownTimeout, 0.0, 600.0);
    } else if (arg == "--no-render") {
      bool off = false;
      ok = flag(off);
      if (ok) r.enabled = false;
    } else if (arg == "--render-size") {
      ok = need();
      if (ok) {
        auto x = value.find('x');
        auto w = x == std::string::npos ? std::nullopt : parse_unsigned(value.substr(0, x));
        auto h = x == std::string::npos ? std::nullopt : parse_unsigned(value.substr(x + 1));
        if (!w || !h || *w < 1 || *h < 1 || *w > 3840 || *h > 2160) {
          ok = false;
          out.message = "--render-size: expected WxH within 1x1..3840x2160, got '" + value + "'";
        } else {
          r.width = static_cast<int>(*w);
          r.height = static_cast<int>(*h);
        }
      }
    } else if (arg == "--render-fps") {
      ok = seconds(r.fps, 0.0, kMaxRenderFps);
    } else if (arg == "--window") {
      ok = flag(r.window);
    } else if (arg == "--output-dir") {
      ok = need();
      r.outputDir = value;
      d.outputDir = value;
      if (ok && value.empty()) ok = false, out.message = "--output-dir needs a directory";
    } else if (arg == "--clips" || arg == "--expressions") {
      ok = need();
      if (ok && value.empty()) ok = false, out.message = arg + " needs a directory";
      if (ok) (arg == "--clips" ? d.realizer.clipDirectories : d.realizer.expressionDirectories).push_back(value);
    } else if (arg == "--max-clip-seconds") {
      ok = seconds(d.maxClipSeconds, 1.0, 86400.0);
    } else if (arg == "--still-on-exit") {
      ok = need();
      r.stillOnExit = value;
      if (ok && value.empty()) ok = false, out.message = "--still-on-exit needs a path";
    } else if (arg == "--max-pending-stills") {
      ok = count(r.maxPendingStills, 1, 1024);
    } else if (arg == "--http-port") {
      ok = count(out.http.port, 0, 65535);
    } else if (arg == "--no-http") {
      bool off = false;
      ok = flag(off);
      if (ok) out.http.enabled = false;
    } else if (arg == "--web-root") {
      ok = need();
      out.http.webRoot = value;
      if (ok && value.empty()) ok = false, out.message = "--web-root needs a directory";
    } else if (arg == "--record") {
      ok = need();
      out.record = value;
      if (ok && value.empty()) ok = false, out.message = "--record needs a path";
    } else if (arg == "--audio-out") {
      ok = flag(out.audioOut);
    } else if (arg == "--audio-player") {
      ok = need();
      out.audioPlayer = value;
      if (ok && value.empty()) ok = false, out.message = "--audio-player needs a program";
    } else if (arg == "--log-connections") {
      ok = flag(d.logConnections);
    } else if (arg == "--max-input-queue") {
      ok = count(d.maxInputQueueBytes, 1024, std::size_t{1} << 32);
    } else if (arg == "--max-total-input") {
      ok = count(d.maxTotalInputBytes, 1024, std::size_t{1} << 36);
    } else if (arg == "--max-blocks-per-client") {
      ok = count(d.maxBlocksPerClient, 0, kHuge);
    } else if (arg == "--max-clients-per-address") {
      std::size_t n = 0;
      ok = count(n, 0, 100000);
      if (ok) d.maxClientsPerAddress = n;
    } else if (arg == "--idle-timeout") {
      double t = 0;
      ok = seconds(t, 0.0, 1e6);
      if (ok) d.idleTimeout = t;
    } else if (arg == "--token") {
      ok = need();
      d.token = value;
      if (ok && value.empty()) ok = false, out.message = "--token needs a value (or 'auto')";
    } else if (arg == "--token-file") {
      ok = need();
      out.tokenFile = value;
      if (ok && value.empty()) ok = false, out.message = "--token-file needs a path";
    } else if (arg == "--allow-host" || arg == "--allow-origin") {
      ok = need();
      if (ok && value.empty()) ok = false, out.message = arg + " needs a value";
      if (ok) (arg == "--allow-host" ? out.http.allowHosts : out.http.allowOrigins).push_back(value);
    } else if (arg == "--allow-foreign-stop") {
      ok = flag(d.allowForeignStop);
    } else {
      out.message = "unknown option '" + std::string(argv[i]) + "' (see --help)";
      return CommandLineResult::Error;
    }
    if (!ok) return CommandLineResult::Error;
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
    if (auto problem = token_problem(d.token); !problem.empty()) {
      out.message = "--token: " + problem;
      return CommandLineResult::Error;
    }
  }
  if (d.token.empty() && !is_loopback_address(d.bindAddress)) {
    out.message = protected_mode_refusal(d.bindAddress);
    return CommandLineResult::Error;
  }
  return CommandLineResult::Run;
}

}  // namespace vagus::server
