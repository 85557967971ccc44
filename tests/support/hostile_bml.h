// Hostile BML documents shared by the parser's tests, its security test and bench/parse.cpp:
// the shapes that once held the daemon's clock thread for seconds.
#pragma once

#include <string>
#include <string_view>

namespace vagus::test {

// A block `id` with `n` attributes: all on one <wait> (about 0.9 MB at n = 80,000, refused by
// kMaxAttributesPerElement), or `spread` over n/20 <wait>s of 20 prefixed attributes each,
// every prefix declared on <bml> (within the parser's limits: 4,000 behaviours at 80,000).
inline std::string many_attributes(int n, bool spread, std::string_view id = "b") {
  std::string xml =
      "<bml xmlns=\"http://www.bml-initiative.org/bml/bml-1.0\" id=\"" + std::string(id) + "\"";
  if (!spread) {
    xml += "><wait id=\"w\" end=\"0.2\"";
    for (int i = 0; i < n; ++i) xml += " at" + std::to_string(i) + "=\"\"";
    return xml + "/></bml>";
  }
  constexpr int kPerElement = 20;
  for (int p = 0; p < kPerElement; ++p) xml += " xmlns:p" + std::to_string(p) + "=\"urn:x\"";
  xml += ">";
  for (int e = 0; e < n / kPerElement; ++e) {
    xml += "<wait id=\"w" + std::to_string(e) + "\"";
    for (int p = 0; p < kPerElement; ++p) xml += " p" + std::to_string(p) + ":a=\"\"";
    xml += "/>";
  }
  return xml + "</bml>";
}

}  // namespace vagus::test
