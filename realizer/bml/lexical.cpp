// Numbers, identifiers and case folding for BML text. Locale-independent on purpose: a BML
// document means the same on every machine.
#include "lexical.h"

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>

#include "vagus/utf8.h"

namespace vagus::bml::lexical {

namespace {

bool is_digit(char c) { return c >= '0' && c <= '9'; }
bool is_ascii_letter(char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); }
bool is_non_ascii(char c) { return static_cast<unsigned char>(c) >= 0x80; }
char upper(char c) { return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c; }

}  // namespace

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

std::string_view trim(std::string_view text) {
  while (!text.empty() && is_space(text.front())) text.remove_prefix(1);
  while (!text.empty() && is_space(text.back())) text.remove_suffix(1);
  return text;
}

std::optional<double> parse_number(std::string_view text, bool allow_sign) {
  // Check the grammar first: std::from_chars alone would accept "inf", "nan" and hex forms.
  std::size_t i = 0;
  const std::size_t n = text.size();
  bool negative = false;
  if (i < n && (text[i] == '+' || text[i] == '-')) {
    if (!allow_sign) return std::nullopt;
    negative = text[i] == '-';
    ++i;
  }
  const std::size_t mantissa_begin = i;
  std::size_t int_digits = 0;
  while (i < n && is_digit(text[i])) ++i, ++int_digits;
  std::size_t frac_digits = 0;
  if (i < n && text[i] == '.') {
    ++i;
    while (i < n && is_digit(text[i])) ++i, ++frac_digits;
  }
  if (int_digits + frac_digits == 0) return std::nullopt;
  if (i < n && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < n && (text[i] == '+' || text[i] == '-')) ++i;
    std::size_t exp_digits = 0;
    while (i < n && is_digit(text[i])) ++i, ++exp_digits;
    if (exp_digits == 0) return std::nullopt;
  }
  if (i != n) return std::nullopt;

  // from_chars takes no '+' and no leading '.': hand it a normalised copy (on the stack:
  // numbers longer than the buffer are not times or amounts anyone writes).
  const std::string_view mantissa = text.substr(mantissa_begin);
  char body[128];
  std::size_t length = 0;
  if (mantissa.front() == '.') body[length++] = '0';
  if (mantissa.size() + length > sizeof body) return std::nullopt;
  for (char c : mantissa) body[length++] = c;
  double value = 0.0;
  const auto [end, ec] = std::from_chars(body, body + length, value);
  // Overflow and underflow both come back as result_out_of_range: neither is a usable time
  // or amount, so both are refused rather than silently turned into 0 or infinity.
  if (ec != std::errc() || end != body + length) return std::nullopt;
  if (!std::isfinite(value)) return std::nullopt;
  return negative ? -value : value;
}

std::optional<int> parse_index(std::string_view text) {
  if (text.empty()) return std::nullopt;
  int value = 0;
  for (char c : text) {
    if (!is_digit(c)) return std::nullopt;
    if (value > (std::numeric_limits<int>::max() - (c - '0')) / 10) return std::nullopt;
    value = value * 10 + (c - '0');
  }
  return value;
}

bool is_identifier(std::string_view text) {
  if (text.empty()) return false;
  const char first = text.front();
  if (!(is_ascii_letter(first) || first == '_' || is_non_ascii(first))) return false;
  for (char c : text.substr(1)) {
    if (!(is_ascii_letter(c) || is_digit(c) || c == '_' || c == '-' || c == '.' ||
          is_non_ascii(c))) {
      return false;
    }
  }
  return valid_utf8(text);
}

std::string quoted(std::string_view text) {
  if (text.size() <= kMaxQuotedBytes) return "'" + std::string(text) + "'";
  std::size_t cut = kMaxQuotedBytes;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;
  return "'" + std::string(text.substr(0, cut)) + "...' (" + std::to_string(text.size()) +
         " bytes)";
}

std::string to_upper(std::string_view text) {
  std::string out(text);
  for (char& c : out) c = upper(c);
  return out;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (upper(a[i]) != upper(b[i])) return false;
  }
  return true;
}

std::string format_number(double value) {
  char buffer[64];
  // Plain decimals for the magnitudes BML uses ("100000", not "1e+05"), exponents beyond.
  const double magnitude = std::abs(value);
  const bool plain = magnitude == 0.0 || (magnitude >= 1e-6 && magnitude < 1e15);
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, value,
                    plain ? std::chars_format::fixed : std::chars_format::general);
  if (ec != std::errc()) return "0";
  return std::string(buffer, end);
}

}  // namespace vagus::bml::lexical
