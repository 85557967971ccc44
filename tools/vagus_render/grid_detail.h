// What the parts of vagus_grid share (grid_read.cpp, grid_yaml.cpp, grid_items.cpp,
// grid_manifest.cpp, grid_render.cpp); not part of grid.h.
#pragma once

#include <charconv>
#include <cctype>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "grid.h"

namespace vagus::grid::detail {

// Shortest decimal text that reads back as the same float (std::to_chars: the same on every
// platform, fixed notation unless the exponent form is shorter).
inline std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<float>(v));
  return std::string(buf, r.ptr);
}

// A name as a file-name and BML-id safe slug part: lower-case letters and digits, '-' for
// anything else (runs collapsed).
inline std::string slug(std::string_view name) {
  std::string out;
  for (char c : name) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u)) out += static_cast<char>(std::tolower(u));
    else if (c == '.') out += 'p';
    else if (!out.empty() && out.back() != '-') out += '-';
  }
  while (!out.empty() && out.back() == '-') out.pop_back();
  return out.empty() ? "x" : out;
}

// The manifest's word for an item's autonomic signs.
inline const char* autonomic_kind(const Autonomic& a) {
  return a.mode ? ans_mode_name(*a.mode) : "explicit";
}

inline const char* kind_name(Identity::Kind k) {
  switch (k) {
    case Identity::Kind::Mean: return "mean";
    case Identity::Kind::Random: return "random";
    case Identity::Kind::Weights: break;
  }
  return "weights";
}

// A decimal number of 1..6 digits, the whole of `text` (no sign, no spaces).
inline std::optional<int> small_number(std::string_view text) {
  if (text.empty() || text.size() > 6) return std::nullopt;
  int v = 0;
  for (char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + (c - '0');
  }
  return v;
}

// Writes `file` through FILE.part and a rename, so that a reader never sees half of it.
bool write_text_atomic(const std::filesystem::path& file, const std::string& text,
                       std::string& error);
std::optional<std::string> read_text(const std::filesystem::path& file);

// The line of each JSON pointer of a grid read from YAML, for its errors.
using LineMap = std::map<std::string, int>;

// The YAML text as the JSON tree of the grid reader, with the line of every pointer
// (grid_yaml.cpp). nullopt when it is not YAML or breaks its rules; the errors say why and where.
std::optional<nlohmann::json> yaml_to_json(std::string_view text, const std::string& file,
                                           LineMap& lines, std::vector<std::string>& errors);

}  // namespace vagus::grid::detail
