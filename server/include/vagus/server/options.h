// vagusd's command line: every option maps onto one DaemonOptions / RealizerOptions field.
// `vagusd --help` prints the list with defaults; docs/DAEMON.md explains each.
#pragma once

#include <string>

#include "vagus/server/daemon.h"
#include "vagus/server/render_options.h"

namespace vagus::server {

struct CommandLine {
  DaemonOptions daemon;
  LiveRenderOptions render;
  bool characterGiven = false;  // --character was given: it wins over the loaded character's name
  std::string message;  // Help/Version: what to print; Error: what is wrong
};

enum class CommandLineResult { Run, Help, Version, Error };

// Accepts "--name value" and "--name=value". Bad values are errors, never clamped silently.
CommandLineResult parse_command_line(int argc, const char* const* argv, CommandLine& out);

std::string daemon_usage();

}  // namespace vagus::server
