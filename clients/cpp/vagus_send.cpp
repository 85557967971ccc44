// vagus-send: sends BML files (or stdin) to vagusd, prints the feedback, waits for every block
// it sent to end.
//
//   vagus-send examples/demo.bml                 # 127.0.0.1:7500, real time
//   vagus-send --port 7511 --strict a.bml b.bml  # exit 1 on any warningFeedback
//   vagus-send --advance 0.1 test.bml            # a --virtual-time daemon: drive its clock
//   cat x.bml | vagus-send -                     # stdin
//   vagus-send --still-at demo:joy:attackPeak=peak.png --still end.png examples/demo.bml
//
// How it knows when it is done: it frames its own input with the daemon's BmlFramer and reads
// each root's id. After every document it sends <?vagus time?>; the daemon answers that after
// it has performed the document, so by the answer every block is known to be accepted
// (predictionFeedback or blockProgress seen) or refused (a block-level warningFeedback and no
// prediction). It then waits for `<id>:end` of every accepted block.
//
// Stills: --still-at SYNC=PATH sends <?vagus still PATH?> as soon as the feedback for SYNC
// (a syncPointProgress or blockProgress id such as demo:joy:attackPeak) arrives, so the
// daemon draws the face within a tick of that moment; --still PATH sends one after every
// block has ended. Each still is answered with <?vagus still WRITTEN?> (printed) or a
// warningFeedback, and vagus-send waits for every answer.
//
// Recording and frames: --record PATH sends <?vagus record start PATH?> before the documents
// and <?vagus record stop?> once every block has ended, and waits for the finished file's
// answer; --clip PATH does the same with <?vagus clip start|stop?>, recording the performance
// as a key-frame clip (docs/EXPRESSIONS.md); --frame PATH fetches the daemon's latest frame over HTTP (GET /frame.png, or
// /frame.jpg for a .jpg PATH, from --http-port) at the end and writes it to PATH.
//
// Token: when the daemon has one in force (docs/DAEMON.md, "Token and protected mode"),
// vagus-send sends <?vagus auth TOKEN?> first, the token from --token, else $VAGUS_TOKEN,
// else the daemon's token file for --port ($XDG_RUNTIME_DIR/vagus/token-PORT or
// ~/.cache/vagus/token-PORT); --frame adds it as ?token=.
//
// Exit status: 0 done; 1 --strict and a warningFeedback arrived; 2 --timeout passed;
// 3 usage, file or connection error.
#include <poll.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "vagus/asio.h"
#include <pugixml.hpp>

#include "vagus/cli.h"

#include "vagus/server/framer.h"
#include "vagus/server/token.h"

namespace {

using Clock = std::chrono::steady_clock;
using asio::ip::tcp;

constexpr int kExitOk = 0, kExitWarnings = 1, kExitTimeout = 2, kExitError = 3;

struct Args {
  std::string host = "127.0.0.1";
  std::string port = "7500";
  bool strict = false;
  bool quiet = false;      // print nothing but warnings
  bool verbose = false;    // also print the daemon's <?vagus ...?> answers
  double timeout = 60.0;   // seconds, wall clock
  double advance = 0.0;    // > 0: virtual-time step sent while waiting
  std::vector<std::string> files;
  std::vector<std::string> stillsAtEnd;                          // --still PATH
  std::vector<std::pair<std::string, std::string>> stillsAt;     // --still-at SYNC=PATH
  std::string record;      // --record PATH
  std::string clip;        // --clip PATH
  std::string frame;       // --frame PATH
  std::string httpPort = "7580";
  std::string token;       // --token T; empty: VAGUS_TOKEN, else the daemon's token file
};

// The command line (CLI11, vagus/cli.h); false: exit with `status`, the message printed.
bool parse_args(int argc, char** argv, Args& a, int& status) {
  CLI::App app(
      "Sends BML documents to vagusd and prints its feedback, one element per line; waits\n"
      "until every block sent has ended (blockProgress <id>:end).",
      "vagus-send");
  vagus::cli::configure(app);
  std::vector<std::string> stillsAt;
  app.add_option("files", a.files, "BML files to send; - reads stdin (the default without files)")
      ->type_name("FILE.bml ... | -")->default_str("");
  app.add_option("--host", a.host, "daemon address")->type_name("H");
  app.add_option("--port", a.port, "BML port")->check(CLI::Range(1, 65535))->type_name("P");
  app.add_option("--token", a.token,
                 "the daemon's token (default: $VAGUS_TOKEN, else the token file "
                 "$XDG_RUNTIME_DIR/vagus/token-PORT or ~/.cache/vagus/token-PORT)")
      ->check(vagus::cli::kNonEmpty)->type_name("T");
  app.add_flag("--strict", a.strict, "exit 1 if any warningFeedback arrives");
  app.add_option("--timeout", a.timeout, "give up after S seconds, exit 2")
      ->check(vagus::cli::finite_range(0.0, 1e9))->type_name("S");
  app.add_option("--advance", a.advance,
                 "for a --virtual-time daemon: advance its clock by S while waiting")
      ->check(vagus::cli::finite_range(0.0, 1e6))->type_name("S");
  app.add_flag("--quiet", a.quiet, "print only warnings");
  app.add_flag("--verbose", a.verbose, "also print the daemon's <?vagus ...?> answers");
  vagus::cli::repeatable(
      app.add_option("--still", a.stillsAtEnd,
                     "after every block has ended, ask for a still (PNG + JSON sidecar; "
                     "relative paths go under the daemon's --output-dir); repeatable"))
      ->check(vagus::cli::kNonEmpty)
      ->type_name("PATH");
  vagus::cli::repeatable(app.add_option("--still-at", stillsAt,
                 "ask for a still when the feedback for SYNC arrives (e.g. "
                 "demo:joy:attackPeak=peak.png); repeatable"))
      ->check(CLI::Validator(
          [](std::string& v) -> std::string {
            const auto eq = v.find('=');
            return eq == std::string::npos || eq == 0 || eq + 1 == v.size()
                       ? "wants SYNC=PATH, got '" + v + "'"
                       : "";
          },
          ""))
      ->type_name("SYNC=PATH");
  app.add_option("--record", a.record,
                 "record an MP4 (video + speech audio) from before the first document until "
                 "every block has ended; waits until the file is final")
      ->check(vagus::cli::kNonEmpty)->type_name("PATH");
  app.add_option("--clip", a.clip, "the same as a key-frame clip (.json; replay with vg:animation)")
      ->check(vagus::cli::kNonEmpty)->type_name("PATH");
  app.add_option("--frame", a.frame, "at the end, fetch the latest frame over HTTP (.png or .jpg)")
      ->check(vagus::cli::kNonEmpty)->type_name("PATH");
  app.add_option("--http-port", a.httpPort, "the daemon's HTTP port for --frame")
      ->check(CLI::Range(1, 65535))->type_name("P");
  std::string message;
  switch (vagus::cli::parse(app, argc, argv, message)) {
    case vagus::cli::Parsed::Help:
    case vagus::cli::Parsed::Version:
      std::fputs(message.c_str(), stdout);
      status = kExitOk;
      return false;
    case vagus::cli::Parsed::Error:
      std::fprintf(stderr, "vagus-send: %s\n", message.c_str());
      status = kExitError;
      return false;
    case vagus::cli::Parsed::Run: break;
  }
  for (const auto& v : stillsAt) {
    const auto eq = v.find('=');
    a.stillsAt.emplace_back(v.substr(0, eq), v.substr(eq + 1));
  }
  if (a.files.empty()) a.files.push_back("-");
  return true;
}

// GET http://host:port/path; the body of a 200 answer, or an error message.
bool http_get(const std::string& host, const std::string& port, const std::string& path,
              std::string& body, std::string& error) {
  try {
    asio::io_context io;
    tcp::socket s(io);
    tcp::resolver resolver(io);
    asio::connect(s, resolver.resolve(host, port));
    std::string request = "GET " + path + " HTTP/1.1\r\nHost: " + host +
                          "\r\nConnection: close\r\n\r\n";
    asio::write(s, asio::buffer(request));
    std::string all;
    char buf[65536];
    boost::system::error_code ec;
    while (true) {
      std::size_t n = s.read_some(asio::buffer(buf), ec);
      all.append(buf, n);
      if (ec) break;
    }
    auto end = all.find("\r\n\r\n");
    if (end == std::string::npos || !all.starts_with("HTTP/1.")) {
      error = "no HTTP answer";
      return false;
    }
    std::string status = all.substr(9, 3);
    if (status != "200") {
      error = "HTTP " + all.substr(9, all.find("\r\n") - 9);
      return false;
    }
    body = all.substr(end + 4);
    return true;
  } catch (const std::exception& e) {
    error = e.what();
    return false;
  }
}

bool read_input(const std::string& name, std::string& out) {
  if (name == "-") {
    out.assign(std::istreambuf_iterator<char>(std::cin), std::istreambuf_iterator<char>());
    return true;
  }
  std::ifstream in(name, std::ios::binary);
  if (!in) return false;
  out.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return true;
}

// One feedback line, classified just enough to follow blocks.
struct Line {
  enum class Kind { BlockStart, BlockEnd, Warning, Prediction, Time, Still, Other } kind =
      Kind::Other;
  std::string block;  // block id the line is about ("" when unknown)
  std::string id;     // the feedback id (syncPointProgress, blockProgress)
  bool stillAnswer = false;  // a warning that answers a still request
  bool blockLevel = false;  // a warning about the block itself (id without ':')
};

Line classify(const std::string& text) {
  Line l;
  if (text.starts_with("<?vagus time")) {
    l.kind = Line::Kind::Time;
    return l;
  }
  if (text.starts_with("<?vagus still") || text.starts_with("<?vagus record") ||
      text.starts_with("<?vagus clip")) {
    l.kind = Line::Kind::Still;
    return l;
  }
  pugi::xml_document doc;
  if (!doc.load_buffer(text.data(), text.size())) return l;
  pugi::xml_node root = doc.document_element();
  std::string name = root.name();
  if (auto c = name.find(':'); c != std::string::npos) name = name.substr(c + 1);
  std::string id = root.attribute("id").value();
  l.id = id;
  if (name == "blockProgress") {
    auto c = id.rfind(':');
    if (c == std::string::npos) return l;
    l.block = id.substr(0, c);
    std::string what = id.substr(c + 1);
    l.kind = what == "end" ? Line::Kind::BlockEnd : Line::Kind::BlockStart;
  } else if (name == "warningFeedback") {
    l.kind = Line::Kind::Warning;
    // The daemon's still, record and clip warnings carry no id and say which they answer.
    std::string said = root.child_value();
    l.stillAnswer = id.empty() && (said.find("still") != std::string::npos ||
                                   said.find("record") != std::string::npos ||
                                   said.find("clip") != std::string::npos);
    auto c = id.find(':');
    l.block = id.substr(0, c);
    l.blockLevel = c == std::string::npos;
  } else if (name == "predictionFeedback") {
    l.kind = Line::Kind::Prediction;
    for (pugi::xml_node n : root.children()) {
      std::string child = n.name();
      if (child == "bml" || child.ends_with(":bml")) {
        l.block = n.attribute("id").value();
        break;
      }
    }
  }
  return l;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (int status = kExitOk; !parse_args(argc, argv, args, status)) return status;

  // Frame the input here too: to know the block ids, and to send one document at a time
  // followed by a barrier.
  std::vector<std::string> documents;
  std::vector<std::string> ids;
  for (const auto& f : args.files) {
    std::string text;
    if (!read_input(f, text)) {
      std::fprintf(stderr, "vagus-send: cannot read %s\n", f.c_str());
      return kExitError;
    }
    vagus::server::BmlFramer framer({.maxDocumentBytes = std::size_t{1} << 30});
    std::vector<vagus::server::BmlMessage> frames;
    framer.feed(text, frames);
    if (framer.finish(frames) > 0)
      std::fprintf(stderr, "vagus-send: %s ends inside a document; that part is not sent\n",
                   f.c_str());
    for (auto& fr : frames) {
      if (fr.kind == vagus::server::BmlMessage::Kind::Document) {
        documents.push_back(std::move(fr.text));
        ids.push_back(fr.blockId);
      } else if (fr.kind == vagus::server::BmlMessage::Kind::Instruction) {
        documents.push_back("<?vagus " + fr.text + "?>");
        ids.emplace_back();
      } else if (fr.kind == vagus::server::BmlMessage::Kind::StrayText) {
        std::fprintf(stderr, "vagus-send: %s: text outside a document skipped: %s\n", f.c_str(),
                     fr.text.c_str());
      }
    }
  }

  asio::io_context io;
  tcp::socket socket(io);
  try {
    tcp::resolver resolver(io);
    asio::connect(socket, resolver.resolve(args.host, args.port));
    socket.set_option(tcp::no_delay(true));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "vagus-send: cannot connect to %s:%s: %s\n", args.host.c_str(),
                 args.port.c_str(), e.what());
    return kExitError;
  }

  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(args.timeout));
  std::set<std::string> sent, accepted, refusedCandidates, ended;
  std::size_t barriersOwed = 0;  // <?vagus time?> answers still to come
  bool warnings = false;

  std::string request;
  const std::string token = vagus::server::find_client_token(
      args.token, static_cast<std::uint16_t>(std::strtoul(args.port.c_str(), nullptr, 10)));
  if (!token.empty()) request += vagus::server::auth_line(token);
  std::size_t stillsOwed = 0;
  if (!args.record.empty()) {
    request += "<?vagus record start " + args.record + "?>\n";
    ++stillsOwed;
  }
  if (!args.clip.empty()) {
    request += "<?vagus clip start " + args.clip + "?>\n";
    ++stillsOwed;
  }
  for (std::size_t i = 0; i < documents.size(); ++i) {
    request += documents[i];
    request += "\n<?vagus time?>\n";
    ++barriersOwed;
    if (!ids[i].empty()) sent.insert(ids[i]);
  }
  boost::system::error_code ec;
  asio::write(socket, asio::buffer(request), ec);
  if (ec) {
    std::fprintf(stderr, "vagus-send: write failed: %s\n", ec.message().c_str());
    return kExitError;
  }

  auto pending = [&] {
    std::size_t n = 0;
    for (const auto& id : sent)
      if (!ended.contains(id) && !(refusedCandidates.contains(id) && !accepted.contains(id))) ++n;
    return n;
  };

  bool endStillsSent = args.stillsAtEnd.empty() && args.record.empty() && args.clip.empty();
  auto ask_still = [&](const std::string& path) {
    std::string ask = "<?vagus still " + path + "?>\n";
    asio::write(socket, asio::buffer(ask), ec);
    if (!ec) ++stillsOwed;
  };

  std::string buffer;
  char chunk[65536];
  bool advanceInFlight = false;
  while (barriersOwed > 0 || pending() > 0 || stillsOwed > 0 || !endStillsSent) {
    if (barriersOwed == 0 && pending() == 0 && !endStillsSent) {
      for (const auto& path : args.stillsAtEnd) ask_still(path);
      if (!args.record.empty()) {
        asio::write(socket, asio::buffer(std::string("<?vagus record stop?>\n")), ec);
        if (!ec) ++stillsOwed;
      }
      if (!args.clip.empty()) {
        asio::write(socket, asio::buffer(std::string("<?vagus clip stop?>\n")), ec);
        if (!ec) ++stillsOwed;
      }
      endStillsSent = true;
      continue;
    }
    if (barriersOwed == 0 && pending() > 0 && args.advance > 0 && !advanceInFlight) {
      std::string step = "<?vagus advance " + std::to_string(args.advance) + "?>\n";
      asio::write(socket, asio::buffer(step), ec);
      if (ec) break;
      advanceInFlight = true;
    }
    auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
    if (left.count() <= 0) {
      std::fprintf(stderr, "vagus-send: timeout: %zu block(s) not ended\n", pending());
      return kExitTimeout;
    }
    pollfd p{socket.native_handle(), POLLIN, 0};
    int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r <= 0) continue;
    std::size_t n = socket.read_some(asio::buffer(chunk), ec);
    if (ec) {
      std::fprintf(stderr, "vagus-send: connection closed by the daemon: %zu block(s) not ended\n",
                   pending());
      return warnings && args.strict ? kExitWarnings : kExitError;
    }
    buffer.append(chunk, n);
    std::size_t nl;
    while ((nl = buffer.find('\n')) != std::string::npos) {
      std::string text = buffer.substr(0, nl);
      buffer.erase(0, nl + 1);
      if (text.empty()) continue;
      Line l = classify(text);
      switch (l.kind) {
        case Line::Kind::Time:
          if (advanceInFlight && barriersOwed == 0) {
            advanceInFlight = false;
          } else if (barriersOwed > 0) {
            --barriersOwed;
            // Every document so far has been performed: blocks with a block-level warning
            // and no sign of acceptance were refused.
          }
          if (args.verbose) std::printf("%s\n", text.c_str());
          continue;
        case Line::Kind::Still:
          if (stillsOwed > 0) --stillsOwed;
          break;
        case Line::Kind::BlockStart:
        case Line::Kind::Prediction: accepted.insert(l.block); break;
        case Line::Kind::BlockEnd:
          accepted.insert(l.block);
          ended.insert(l.block);
          break;
        case Line::Kind::Warning:
          warnings = true;
          if (l.stillAnswer && stillsOwed > 0) --stillsOwed;
          if (l.blockLevel) refusedCandidates.insert(l.block);
          break;
        case Line::Kind::Other: break;
      }
      if (!l.id.empty())
        for (const auto& [sync, path] : args.stillsAt)
          if (sync == l.id) ask_still(path);
      if (!args.quiet || l.kind == Line::Kind::Warning || l.kind == Line::Kind::Still)
        std::printf("%s\n", text.c_str());
    }
    std::fflush(stdout);
  }
  std::fflush(stdout);
  if (!args.frame.empty()) {
    std::string body, error;
    const std::string path = args.frame.ends_with(".jpg") || args.frame.ends_with(".jpeg")
                                 ? "/frame.jpg"
                                 : "/frame.png";
    // The token goes in the request only, not in messages.
    const std::string query = token.empty() ? "" : "?token=" + token;
    if (!http_get(args.host, args.httpPort, path + query, body, error)) {
      std::fprintf(stderr, "vagus-send: --frame: GET %s from %s:%s failed: %s\n", path.c_str(),
                   args.host.c_str(), args.httpPort.c_str(), error.c_str());
      return kExitError;
    }
    std::ofstream out(args.frame, std::ios::binary);
    out.write(body.data(), static_cast<std::streamsize>(body.size()));
    if (!out) {
      std::fprintf(stderr, "vagus-send: cannot write %s\n", args.frame.c_str());
      return kExitError;
    }
    if (!args.quiet) std::printf("frame %s (%zu bytes)\n", args.frame.c_str(), body.size());
  }
  return warnings && args.strict ? kExitWarnings : kExitOk;
}
