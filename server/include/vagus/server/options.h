// vagusd's command line: every option maps onto one DaemonOptions / RealizerOptions field.
// `vagusd --help` prints the list with defaults; docs/DAEMON.md explains each.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "vagus/server/daemon.h"
#include "vagus/server/render_options.h"

namespace vagus::server {

inline constexpr std::uint16_t kDefaultHttpPort = 7580;

// The HTTP side (vagus_http, docs/HTTP.md): frames, status, POST /bml, /ws, the panel.
struct HttpCommandLine {
  bool enabled = true;                      // --no-http: none
  std::uint16_t port = kDefaultHttpPort;    // 0: the system picks (printed as http-port=N)
  std::string webRoot;                      // empty: VAGUS_WEB_ROOT, else the source tree's clients/web
  std::vector<std::string> allowHosts;      // --allow-host: Host values served besides loopback
  std::vector<std::string> allowOrigins;    // --allow-origin: Origins accepted besides the daemon's
};

// Face outputs to other engines (docs/OUTPUTS.md). The destinations come from the command line
// only, never from a client (docs/SECURITY.md); vagusd resolves and checks them at start.
struct FaceOutputCommandLine {
  std::string livelink;         // --livelink HOST[:PORT]: LiveLink Face UDP, "" off
  double livelinkFps = 0.0;     // --livelink-fps: packets a second, 0: every tick
  std::string livelinkSubject;  // --livelink-subject: "" the character's name
  std::string vmc;              // --vmc HOST[:PORT]: the VMC protocol (OSC/UDP), "" off
  std::string vmcNames = "vrm0";  // --vmc-names vrm0|vrm1|arkit
  double vmcFps = 0.0;          // --vmc-fps
};

// BML over a message broker's STOMP connector (docs/BROKER.md). The broker and the
// credentials come from the command line only; what arrives from the broker is untrusted.
inline constexpr std::uint16_t kDefaultStompPort = 61613;
inline constexpr const char* kDefaultStompRequestTopic = "asap.bml.request";
inline constexpr const char* kDefaultStompFeedbackTopic = "asap.bml.feedback";
inline constexpr std::size_t kMaxStompNameBytes = 256;  // a topic, a login, a passcode
struct StompCommandLine {
  std::string broker;           // --stomp HOST[:PORT], "" off
  std::string host;             // parsed from broker
  std::uint16_t port = kDefaultStompPort;
  std::string requestTopic = kDefaultStompRequestTopic;    // --stomp-request
  std::string feedbackTopic = kDefaultStompFeedbackTopic;  // --stomp-feedback
  std::string vhmsgTopic;       // --stomp-vhmsg TOPIC: vrSpeak from this VHMsg scope, "" none
  std::string login;            // --stomp-login, or the first line of --stomp-login-file
  std::string passcode;         // the second line of --stomp-login-file
  std::string loginFile;        // --stomp-login-file PATH
  bool allowInstructions = false;  // --stomp-allow-instructions
};

struct CommandLine {
  DaemonOptions daemon;
  LiveRenderOptions render;
  HttpCommandLine http;
  FaceOutputCommandLine faceOutputs;
  StompCommandLine stomp;
  std::string record;           // --record PATH: record video (and speech audio) from start-up
  bool audioOut = false;        // --audio-out: play speech on the sound device (real time)
  std::string audioPlayer;      // --audio-player CMD: the player instead of aplay
  bool characterGiven = false;  // --character was given: it wins over the loaded character's name
  // --avatar: the head vagusd loads and draws, as vagus-render's --character names it ("ict",
  // "builtin", a .glb/.gltf/.vrm file, a character pack folder); empty: the default character
  // (docs/CHARACTERS.md).
  std::string avatar;
  std::string tokenFile;        // --token-file PATH: where daemon.token was read from
  bool tokenGenerated = false;  // --token auto: daemon.token is fresh from /dev/urandom
  std::string message;  // Help/Version: what to print; Error: what is wrong
};

enum class CommandLineResult { Run, Help, Version, Error };

// Accepts "--name value" and "--name=value". Bad values are errors, never clamped silently.
// Also settles the token (--token, --token auto, --token-file) and refuses a non-loopback
// --bind without one (protected mode).
CommandLineResult parse_command_line(int argc, const char* const* argv, CommandLine& out);

std::string daemon_usage();

}  // namespace vagus::server
