// vagusd: the Vagus behaviour realizer daemon. See docs/DAEMON.md.
#include <csignal>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "vagus/character_io.h"
#include "vagus/server/daemon.h"
#include "vagus/server/options.h"
#include "vagus/server/render_sink.h"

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

  // The character is loaded before the realizer exists: feedback names it (characterId)
  // unless --character says otherwise.
  std::shared_ptr<vagus::server::RenderSink> sink;
  if (cl.render.enabled) {
    std::string log;
    auto character = std::make_shared<const vagus::Character>(vagus::load_default_character(&log));
    std::istringstream lines(log);
    for (std::string line; std::getline(lines, line);)
      if (!line.empty()) std::fprintf(stderr, "vagusd: %s\n", line.c_str());
    std::fprintf(stderr, "vagusd: character '%s' from %s\n", character->name.c_str(),
                 character->source.c_str());
    if (!cl.characterGiven) cl.daemon.realizer.characterId = character->name;
    sink = std::make_shared<vagus::server::RenderSink>(cl.render, std::move(character));
  }

  vagus::server::Daemon daemon(cl.daemon);
  if (sink) {
    sink->open();  // a renderer that cannot start is logged; feedback is served regardless
    daemon.add_tick_sink(sink);
  }
  if (auto error = daemon.listen(); !error.empty()) {
    std::fprintf(stderr, "vagusd: %s\n", error.c_str());
    return 2;
  }
  std::fprintf(stderr, "vagusd: listening on %s:%u (%s time, character '%s', rendering %s)\n",
               cl.daemon.bindAddress.c_str(), daemon.bml_port(),
               cl.daemon.virtualTime ? "virtual" : "real", cl.daemon.realizer.characterId.c_str(),
               sink ? "on" : "off");
  // Machine-readable, flushed: scripts and tests started with --bml-port 0 read it.
  std::printf("bml-port=%u\n", daemon.bml_port());
  std::fflush(stdout);
  int rc = daemon.run();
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
