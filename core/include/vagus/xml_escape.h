// The one escaping routine for the XML Vagus writes: feedback lines, generated BML (stimulus
// grids), sidecar-free text in attributes and elements alike.
//
//   std::string line = "<x a=\"";
//   vagus::append_xml_escaped(line, userText);
//   line += "\"/>";
#pragma once

#include <string>
#include <string_view>

namespace vagus {

// Appends `text` with the five markup characters escaped. Newline, carriage return and tab
// become character references, so that an element stays on one line (BML feedback is one
// element per line); other control characters, which XML 1.0 does not allow at all, are left
// out.
inline void append_xml_escaped(std::string& out, std::string_view text) {
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      case '\n': out += "&#10;"; break;
      case '\r': out += "&#13;"; break;
      case '\t': out += "&#9;"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) break;
        out += c;
    }
  }
}

inline std::string xml_escaped(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  append_xml_escaped(out, text);
  return out;
}

}  // namespace vagus
