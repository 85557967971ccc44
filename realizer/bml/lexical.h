// Lexical helpers shared by the BML parser and the sync-reference grammar: numbers, names,
// whitespace and case. Internal to realizer/bml/.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace vagus::bml::lexical {

// XML whitespace (space, tab, CR, LF).
bool is_space(char c);
std::string_view trim(std::string_view text);

// A decimal number as XML Schema's xs:double writes it, without INF/NaN:
//   [+|-] (digits [. digits*] | . digits) [(e|E) [+|-] digits]
// `allow_sign` false refuses a leading sign (offsets carry their sign separately).
// Returns nullopt for anything else, including surrounding text, non-finite results and
// numbers over 127 characters.
std::optional<double> parse_number(std::string_view text, bool allow_sign = true);

// A non-negative decimal integer without sign or fraction ("2", "012"); nullopt when not,
// or when it does not fit in an int.
std::optional<int> parse_index(std::string_view text);

// An NCName-like identifier, as xs:ID allows it: a letter, '_' or a non-ASCII byte first,
// then letters, digits, '_', '-', '.' or non-ASCII bytes. No ':' and no whitespace, so that
// ids can be named in sync references.
// Well-formed UTF-8 is required too: ids are echoed in feedback.
bool is_identifier(std::string_view text);

// Longest part of a value that a message quotes; longer values are cut (at a character
// boundary) and marked, so that a warning never echoes a whole hostile document.
inline constexpr std::size_t kMaxQuotedBytes = 80;

// 'text' for messages, cut to kMaxQuotedBytes.
std::string quoted(std::string_view text);

std::string to_upper(std::string_view text);
bool iequals(std::string_view a, std::string_view b);

// Shortest text that reads back as the same double: "0.5", "100000", "1e-07".
std::string format_number(double value);

}  // namespace vagus::bml::lexical
