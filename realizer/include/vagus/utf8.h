// Text that crosses the trust boundary (BML ids and text, output paths, file contents) must be
// well-formed UTF-8 before it is stored, echoed in feedback or dumped as JSON: a JSON dump of
// malformed UTF-8 throws, and feedback with it is not well-formed XML.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vagus {

// Well-formed UTF-8 (RFC 3629): no overlong forms, no surrogates, nothing above U+10FFFF.
bool valid_utf8(std::string_view text);

// Any C0 control character (U+0000..U+001F) or DEL; tab, newline and carriage return count
// unless allowWhitespace.
bool has_control_characters(std::string_view text, bool allowWhitespace = false);

// The text with every malformed sequence replaced by U+FFFD, for logs and warnings.
std::string sanitize_utf8(std::string_view text);

}  // namespace vagus
