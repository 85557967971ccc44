#include "vagus/server/framer.h"

#include <algorithm>
#include <cstring>

namespace vagus::server {
namespace {

constexpr std::size_t kStraySampleChars = 48;  // how much stray text a warning quotes

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

bool all_space(std::string_view s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return is_space(c); });
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// The value of attribute `id` in a start tag's text ("<bml id='x' ...>"), or "".
std::string attribute_id(std::string_view tag) {
  std::size_t i = 1;
  while (i < tag.size() && !is_space(tag[i]) && tag[i] != '>' && tag[i] != '/') ++i;  // name
  while (i < tag.size()) {
    while (i < tag.size() && is_space(tag[i])) ++i;
    std::size_t nameStart = i;
    while (i < tag.size() && !is_space(tag[i]) && tag[i] != '=' && tag[i] != '>' &&
           tag[i] != '/')
      ++i;
    std::string_view name = tag.substr(nameStart, i - nameStart);
    while (i < tag.size() && is_space(tag[i])) ++i;
    if (i >= tag.size() || tag[i] != '=') {
      if (name.empty()) ++i;  // '/' or '>' or junk: step over it
      continue;
    }
    ++i;
    while (i < tag.size() && is_space(tag[i])) ++i;
    if (i >= tag.size() || (tag[i] != '"' && tag[i] != '\'')) continue;
    char q = tag[i++];
    std::size_t valueStart = i;
    while (i < tag.size() && tag[i] != q) ++i;
    if (name == "id") return std::string(tag.substr(valueStart, i - valueStart));
    ++i;
  }
  return {};
}

// Whether "<bml" at s[i] is followed by a delimiter; -1 when s ends too early to know.
int bml_tag_at(std::string_view s, std::size_t i) {
  if (i + 4 >= s.size()) return -1;
  char d = s[i + 4];
  return (is_space(d) || d == '/' || d == '>') ? 1 : 0;
}

}  // namespace

const char* message_kind_name(BmlMessage::Kind kind) {
  switch (kind) {
    case BmlMessage::Kind::Document: return "document";
    case BmlMessage::Kind::Instruction: return "instruction";
    case BmlMessage::Kind::Oversize: return "oversize";
    case BmlMessage::Kind::StrayText: break;
  }
  return "stray text";
}

BmlFramer::BmlFramer(FramerOptions options) : options_(options) {
  if (options_.maxDocumentBytes < 16) options_.maxDocumentBytes = 16;  // "<bml id='a'/>" fits
}

bool BmlFramer::in_document() const { return !buf_.empty() || cur_ != Construct::None; }

void BmlFramer::feed(std::string_view bytes, std::vector<BmlMessage>& out) {
  if (bytes.empty()) return;
  if (skipping_) {
    skip(bytes);
  } else {
    buf_.append(bytes);
  }
  // pump() may refuse an oversize document and leave the input after it in skipRest_;
  // skip() may find the next <bml> there and hand it back to pump(). Iterate, not recurse.
  while (true) {
    if (!skipping_) pump(out);
    if (!skipping_ || skipRest_.empty()) break;
    std::string rest = std::move(skipRest_);
    skipRest_.clear();
    skip(rest);
  }
}

void BmlFramer::skip(std::string_view bytes) {
  std::string data = std::move(skipCarry_);
  skipCarry_.clear();
  data.append(bytes);
  std::size_t from = 0;
  while (true) {
    std::size_t i = data.find("<bml", from);
    if (i == std::string::npos) break;
    int ok = bml_tag_at(data, i);
    if (ok < 0) {  // "<bml" at the very end: wait for the delimiter
      skipCarry_ = data.substr(i);
      return;
    }
    if (ok == 1) {
      skipping_ = false;
      buf_.assign(data, i, std::string::npos);
      return;
    }
    from = i + 1;
  }
  // Keep the tail that may be the beginning of "<bml".
  std::size_t keep = std::min<std::size_t>(3, data.size());
  std::size_t lt = data.find('<', data.size() - keep);
  if (lt != std::string::npos) skipCarry_ = data.substr(lt);
}

void BmlFramer::begin_skip(std::size_t bytes, std::size_t searchFrom,
                           std::vector<BmlMessage>& out) {
  BmlMessage f;
  f.kind = BmlMessage::Kind::Oversize;
  f.bytes = bytes;
  f.blockId = rootId_;
  out.push_back(std::move(f));
  skipRest_ = searchFrom < buf_.size() ? buf_.substr(searchFrom) : std::string();
  buf_.clear();
  reset_document();
  skipping_ = true;
  skipCarry_.clear();
}

void BmlFramer::reset_document() {
  pos_ = 0;
  cur_ = Construct::None;
  depth_ = 0;
  quote_ = 0;
  bracket_ = 0;
  rootStart_ = std::string::npos;
  rootId_.clear();
}

void BmlFramer::add_stray(std::string_view run) {
  if (straySample_.size() < kStraySampleChars) {
    std::string_view t = strayBytes_ == 0 ? trim(run) : run;
    straySample_.append(t.substr(0, kStraySampleChars - straySample_.size()));
  }
  strayBytes_ += run.size();
}

void BmlFramer::flush_stray(std::vector<BmlMessage>& out) {
  if (strayBytes_ == 0) return;
  BmlMessage f;
  f.kind = BmlMessage::Kind::StrayText;
  f.text = std::string(trim(straySample_));
  f.bytes = strayBytes_;
  out.push_back(std::move(f));
  straySample_.clear();
  strayBytes_ = 0;
}

void BmlFramer::emit_document(std::size_t end, std::vector<BmlMessage>& out) {
  if (end > options_.maxDocumentBytes) {
    // Refused the same way whether its end arrived in the same read or not: framing
    // resumes at the next <bml after it.
    begin_skip(end, end, out);
    return;
  }
  BmlMessage f;
  f.kind = BmlMessage::Kind::Document;
  f.text = buf_.substr(0, end);
  f.bytes = end;
  f.blockId = rootId_;
  out.push_back(std::move(f));
  buf_.erase(0, end);
  reset_document();
}

void BmlFramer::pump(std::vector<BmlMessage>& out) {
  while (!skipping_) {
    if (cur_ != Construct::None) {
      if (!finish_construct(out)) break;
      continue;
    }
    if (pos_ >= buf_.size()) break;
    if (buf_[pos_] == '<') {
      if (depth_ == 0) flush_stray(out);  // markup ends a run of stray text
      if (pos_ + 1 >= buf_.size()) break;
      char n = buf_[pos_ + 1];
      std::size_t prefix = 1;
      if (n == '?') {
        cur_ = Construct::Instruction, prefix = 2;
      } else if (n == '/') {
        cur_ = Construct::EndTag, prefix = 2;
      } else if (n == '!') {
        std::string_view have(buf_.data() + pos_, std::min<std::size_t>(9, buf_.size() - pos_));
        constexpr std::string_view kComment = "<!--", kCdata = "<![CDATA[";
        if (have.starts_with(kComment)) {
          cur_ = Construct::Comment, prefix = kComment.size();
        } else if (have.starts_with(kCdata)) {
          cur_ = Construct::Cdata, prefix = kCdata.size();
        } else if (kComment.starts_with(have) || kCdata.starts_with(have)) {
          break;  // could still become either: wait
        } else {
          cur_ = Construct::Declaration, prefix = 2;
        }
      } else {
        cur_ = Construct::StartTag;
      }
      curStart_ = pos_;
      searchFrom_ = pos_ + prefix;
      quote_ = 0;
      bracket_ = 0;
      continue;
    }
    std::size_t lt = buf_.find('<', pos_);
    std::size_t end = lt == std::string::npos ? buf_.size() : lt;
    if (depth_ > 0) {  // character data inside the document
      pos_ = end;
      continue;
    }
    std::string_view run(buf_.data() + pos_, end - pos_);
    if (strayBytes_ == 0 && all_space(run)) {
      if (pos_ == 0) {
        buf_.erase(0, end);  // whitespace between documents
      } else {
        pos_ = end;  // whitespace inside a prolog
      }
    } else {
      add_stray(run);
      buf_.erase(pos_, end - pos_);
      if (lt != std::string::npos || strayBytes_ >= options_.maxDocumentBytes) flush_stray(out);
    }
  }
  if (!skipping_ && buf_.size() > options_.maxDocumentBytes) {
    begin_skip(buf_.size(), rootStart_ == std::string::npos ? 1 : rootStart_ + 1, out);
  }
}

bool BmlFramer::finish_construct(std::vector<BmlMessage>& out) {
  std::size_t end = std::string::npos;  // one past the construct's final '>'
  auto find_terminator = [&](std::string_view term) {
    std::size_t i = buf_.find(term, searchFrom_);
    if (i == std::string::npos) {
      searchFrom_ = std::max(searchFrom_, buf_.size() >= term.size() - 1
                                              ? buf_.size() - (term.size() - 1)
                                              : std::size_t{0});
      return;
    }
    end = i + term.size();
  };
  switch (cur_) {
    case Construct::Instruction: find_terminator("?>"); break;
    case Construct::Comment: find_terminator("-->"); break;
    case Construct::Cdata: find_terminator("]]>"); break;
    case Construct::EndTag: find_terminator(">"); break;
    case Construct::StartTag:
    case Construct::Declaration: {
      // Quotes may hold '>', so scan character by character.
      std::size_t i = searchFrom_;
      for (; i < buf_.size(); ++i) {
        char c = buf_[i];
        if (quote_ != 0) {
          if (c == quote_) quote_ = 0;
        } else if (c == '"' || c == '\'') {
          quote_ = c;
        } else if (cur_ == Construct::Declaration && c == '[') {
          ++bracket_;
        } else if (cur_ == Construct::Declaration && c == ']') {
          if (bracket_ > 0) --bracket_;
        } else if (c == '>' && bracket_ == 0) {
          end = i + 1;
          break;
        }
      }
      if (end == std::string::npos) searchFrom_ = i;
      break;
    }
    case Construct::None: return true;
  }
  if (end == std::string::npos) return false;

  Construct done = cur_;
  cur_ = Construct::None;
  std::size_t start = curStart_;
  pos_ = end;

  switch (done) {
    case Construct::Instruction: {
      if (depth_ != 0) break;
      std::string_view body(buf_.data() + start + 2, end - start - 4);
      std::size_t t = 0;
      while (t < body.size() && !is_space(body[t])) ++t;
      if (body.substr(0, t) != "vagus") break;  // <?xml ...?> and others stay in the prolog
      BmlMessage f;
      f.kind = BmlMessage::Kind::Instruction;
      f.text = std::string(trim(body.substr(t)));
      f.bytes = end - start;
      out.push_back(std::move(f));
      buf_.erase(start, end - start);
      pos_ = start;
      break;
    }
    case Construct::EndTag:
      if (depth_ == 0) {  // an end tag with no document open
        add_stray(std::string_view(buf_.data() + start, end - start));
        buf_.erase(start, end - start);
        pos_ = start;
        flush_stray(out);
        break;
      }
      if (--depth_ == 0) emit_document(end, out);
      break;
    case Construct::StartTag: {
      bool selfClosing = end - start >= 3 && buf_[end - 2] == '/';
      if (depth_ == 0) {
        flush_stray(out);
        rootStart_ = start;
        rootId_ = attribute_id(std::string_view(buf_.data() + start, end - start));
      }
      if (!selfClosing) {
        ++depth_;
      } else if (depth_ == 0) {
        emit_document(end, out);
      }
      break;
    }
    case Construct::Comment:
    case Construct::Cdata:
    case Construct::Declaration:
    case Construct::None: break;
  }
  return true;
}

std::size_t BmlFramer::finish(std::vector<BmlMessage>& out) {
  flush_stray(out);
  std::size_t dropped = 0;
  if (skipping_) {
    dropped = skipCarry_.size();
  } else if (!all_space(buf_)) {
    dropped = buf_.size();
  }
  buf_.clear();
  skipCarry_.clear();
  skipRest_.clear();
  skipping_ = false;
  reset_document();
  return dropped;
}

}  // namespace vagus::server
