// BmlFramer: finds where one BML document ends and the next begins on a byte stream.
//
//   vagus::server::BmlFramer framer({.maxDocumentBytes = 1 << 20});
//   std::vector<vagus::server::BmlMessage> messages;
//   framer.feed(bytes_from_socket, messages);   // any split: a byte at a time is fine
//   for (auto& m : messages) ...                 // Document, Instruction, Oversize, StrayText
//
// Clients send BML documents back to back with nothing but optional whitespace between them
// (no length prefix, no delimiter). The framer tracks just enough XML lexical structure to
// find each document's end without parsing it: start tags (quoted attribute values may hold
// '>' or '/'), self-closing tags, end tags, comments, CDATA sections, processing instructions
// and DOCTYPE declarations (with an internal subset). It counts element depth; a document
// ends when its root element closes. Everything from the first markup after the previous
// document up to that point (XML declaration, comments) is one Document frame. Whether the
// document is well-formed or valid BML is the realizer's business, not the framer's.
//
// Between documents (element depth 0):
//  - whitespace is dropped;
//  - a processing instruction with target `vagus` (`<?vagus advance 0.5?>`) is a control
//    Instruction for the daemon, taken out of the stream (inside a document it is part of
//    the document);
//  - any other text, or a stray end tag, is reported as one StrayText frame per run.
//
// Limit: a document longer than maxDocumentBytes (prolog included) gives one Oversize
// frame, as soon as the limit is passed (an endless document is caught too). The framer
// then discards input until the next `<bml` followed by whitespace, '/' or '>' and
// re-synchronises there, whether or not the refused document's end had already arrived
// (so the result never depends on how reads split the stream); that search ignores
// comments and CDATA, which is sound because '<' cannot occur unescaped in BML text or
// attribute values. Memory stays bounded by maxDocumentBytes plus one read.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace vagus::server {

inline constexpr std::size_t kDefaultMaxDocumentBytes = std::size_t{1} << 20;  // 1 MiB

struct FramerOptions {
  std::size_t maxDocumentBytes = kDefaultMaxDocumentBytes;
};

// One unit of the BML stream, as the framer cuts it out.
struct BmlMessage {
  enum class Kind {
    Document,     // text: one complete document, prolog included
    Instruction,  // text: the data of a top-level <?vagus ...?>, trimmed ("advance 0.5")
    Oversize,     // a document over the limit was refused; bytes: its size when refused
    StrayText,    // text: the start of a run of non-markup text between documents
  };
  Kind kind = Kind::Document;
  std::string text;
  std::size_t bytes = 0;  // bytes of input the message stands for (StrayText: the whole run)
  std::string blockId;    // Document, Oversize: the root's id attribute, when it was read
};

const char* message_kind_name(BmlMessage::Kind kind);

class BmlFramer {
 public:
  explicit BmlFramer(FramerOptions options = {});

  // Consumes bytes and appends every frame they complete, in stream order.
  void feed(std::string_view bytes, std::vector<BmlMessage>& out);

  // End of stream: reports a pending run of stray text and drops an unfinished document.
  // Returns the number of bytes of unfinished document that were dropped (0: clean end).
  std::size_t finish(std::vector<BmlMessage>& out);

  // True while part of a document (or its prolog) is buffered.
  bool in_document() const;
  // True while input is discarded after an over-long document, until the next `<bml`.
  bool resynchronising() const { return skipping_; }
  std::size_t buffered_bytes() const { return buf_.size(); }
  const FramerOptions& options() const { return options_; }

 private:
  enum class Construct { None, StartTag, EndTag, Instruction, Comment, Cdata, Declaration };

  void pump(std::vector<BmlMessage>& out);
  bool finish_construct(std::vector<BmlMessage>& out);  // false: needs more bytes
  void emit_document(std::size_t end, std::vector<BmlMessage>& out);
  void begin_skip(std::size_t bytes, std::size_t searchFrom, std::vector<BmlMessage>& out);
  void skip(std::string_view bytes);
  void flush_stray(std::vector<BmlMessage>& out);
  void add_stray(std::string_view run);
  void reset_document();

  FramerOptions options_;
  std::string buf_;          // the pending frame: prolog and document so far
  std::size_t pos_ = 0;      // everything before pos_ is classified
  Construct cur_ = Construct::None;
  std::size_t curStart_ = 0;    // offset of the current construct's '<'
  std::size_t searchFrom_ = 0;  // where the search for its end resumes
  char quote_ = 0;              // open quote inside a tag or declaration
  int bracket_ = 0;             // '[' depth inside a declaration (DOCTYPE internal subset)
  std::size_t depth_ = 0;       // open elements
  std::size_t rootStart_ = std::string::npos;
  std::string rootId_;

  bool skipping_ = false;
  std::string skipCarry_;  // tail of the discarded input that may begin "<bml"
  std::string skipRest_;   // input after an oversize document, still to be searched

  std::string straySample_;
  std::size_t strayBytes_ = 0;
};

}  // namespace vagus::server
