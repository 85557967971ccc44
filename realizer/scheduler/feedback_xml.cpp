// BML 1.0 feedback as XML: one element per line, in the core namespace.
#include <cstdio>
#include <string>

#include "vagus/bml/ast.h"
#include "vagus/feedback.h"
#include "vagus/xml_escape.h"

namespace vagus {

namespace {

// Microseconds: well below any frame or sync tolerance, short enough to read.
std::string time_text(double t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.6f", t);
  return buf;
}

void attr(std::string& out, const char* name, std::string_view value) {
  out += ' ';
  out += name;
  out += "=\"";
  append_xml_escaped(out, value);
  out += '"';
}

const std::string kNs = std::string(" xmlns=\"") + bml::kCoreNamespace + "\"";

// Standard sync point names become attributes; others (speech markers, stroke:2) children.
bool is_standard_sync(std::string_view s) {
  for (const char* n : {"start", "ready", "strokeStart", "stroke", "strokeEnd", "relax", "end",
                        "attackPeak"})
    if (s == n) return true;
  return false;
}

bool is_vagus_type(std::string_view type) {
  for (const char* n : {"ans", "ansShift", "effector", "effectorShift", "tears", "emotion",
                        "light", "appraisal", "animation", "target"})
    if (type == n) return true;
  return false;
}

struct Writer {
  std::string out;
  void operator()(const BlockProgress& f) {
    out += "<blockProgress";
    out += kNs;
    attr(out, "id", f.id);
    attr(out, "globalTime", time_text(f.globalTime));
    if (!f.characterId.empty()) attr(out, "characterId", f.characterId);
    out += "/>";
  }
  void operator()(const SyncPointProgress& f) {
    out += "<syncPointProgress";
    out += kNs;
    attr(out, "id", f.id);
    attr(out, "time", time_text(f.time));
    attr(out, "globalTime", time_text(f.globalTime));
    if (!f.characterId.empty()) attr(out, "characterId", f.characterId);
    out += "/>";
  }
  void operator()(const bml::Warning& f) {
    out += "<warningFeedback";
    out += kNs;
    attr(out, "id", f.id);
    attr(out, "type", bml::warning_type_name(f.type));
    out += '>';
    append_xml_escaped(out, f.description);
    out += "</warningFeedback>";
  }
  void operator()(const PredictionFeedback& f) {
    out += "<predictionFeedback";
    out += kNs;
    bool vagus = false;
    for (const auto& b : f.behaviours) vagus = vagus || is_vagus_type(b.type);
    if (vagus) {
      out += " xmlns:vg=\"";
      out += bml::kVagusNamespace;
      out += '"';
    }
    out += "><bml";
    attr(out, "id", f.blockId);
    if (!f.characterId.empty()) attr(out, "characterId", f.characterId);
    attr(out, "globalStart", time_text(f.globalStart));
    attr(out, "globalEnd", time_text(f.globalEnd));
    out += "/>";
    for (const auto& b : f.behaviours) {
      std::string element = (is_vagus_type(b.type) ? "vg:" : "") + b.type;
      out += '<';
      out += element;
      attr(out, "id", b.id);
      bool children = false;
      for (const auto& s : b.syncs) {
        if (is_standard_sync(s.sync)) attr(out, s.sync.c_str(), time_text(s.globalTime));
        else children = true;
      }
      if (!children) {
        out += "/>";
        continue;
      }
      out += '>';
      for (const auto& s : b.syncs) {
        if (is_standard_sync(s.sync)) continue;
        out += "<sync";
        attr(out, "id", s.sync);
        attr(out, "time", time_text(s.globalTime));
        out += "/>";
      }
      out += "</" + element + ">";
    }
    out += "</predictionFeedback>";
  }
};

}  // namespace

std::string to_xml(const Feedback& feedback) {
  Writer w;
  std::visit(w, feedback);
  return std::move(w.out);
}

}  // namespace vagus
