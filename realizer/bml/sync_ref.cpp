// The time-value grammar of BML 1.0 attributes and <sync ref>:
//
//   value   := number | ref
//   number  := [+|-] digits [. digits] [(e|E) [+|-] digits]        (seconds from block start)
//   ref     := [block ':'] behaviour ':' sync [':' N] [ws* (+|-) ws* unsigned-number]
//
// Identifiers are NCNames, which may contain '-' and '.': "my-beh:end-0.5" is behaviour
// "my-beh", sync "end", offset -0.5. A sign followed by a number at the end of the last part
// is always read as the offset, so a sync id cannot itself end in "-<number>". A last part
// made only of digits is the index N ("g1:stroke:2"), which an NCName could never be.
#include <array>
#include <span>
#include <string>

#include "lexical.h"
#include "vagus/bml/ast.h"

namespace vagus::bml {

namespace {

std::optional<TimeValue> fail(std::string* error, std::string message) {
  if (error) *error = std::move(message);
  return std::nullopt;
}

using lexical::quoted;

}  // namespace

std::optional<TimeValue> parse_time_value(std::string_view text, std::string* error) {
  const std::string_view whole = lexical::trim(text);
  if (whole.empty()) return fail(error, "empty time value");

  if (auto seconds = lexical::parse_number(whole)) {
    TimeValue value;
    value.seconds = *seconds;
    return value;
  }

  const std::size_t last_colon = whole.rfind(':');
  if (last_colon == std::string_view::npos) {
    const char c = whole.front();
    if ((c >= '0' && c <= '9') || c == '+' || c == '-' || c == '.') {
      return fail(error, quoted(whole) + " is not a number");
    }
    return fail(error, quoted(whole) +
                           " is neither a number nor a sync reference "
                           "[block:]behaviour:sync[:N][+|-offset]");
  }

  // Split off the offset: the first '+' or '-' after the last ':' that is followed by nothing
  // but an unsigned number (whitespace allowed around the sign).
  std::string_view ref_text = whole;
  double offset = 0.0;
  for (std::size_t p = last_colon + 1; p < whole.size(); ++p) {
    if (whole[p] != '+' && whole[p] != '-') continue;
    const std::string_view tail = lexical::trim(whole.substr(p + 1));
    if (auto number = lexical::parse_number(tail, /*allow_sign=*/false)) {
      offset = whole[p] == '-' ? -*number : *number;
      ref_text = lexical::trim(whole.substr(0, p));
      break;
    }
  }

  // Split the reference into its ':' parts; whitespace around a ':' is tolerated.
  std::array<std::string_view, 4> part_storage;
  std::size_t count = 0;
  std::size_t begin = 0;
  while (true) {
    const std::size_t colon = ref_text.find(':', begin);
    if (count == part_storage.size()) {
      return fail(error, "too many ':' in " + quoted(whole) +
                             ": expected [block:]behaviour:sync[:N]");
    }
    part_storage[count++] = lexical::trim(ref_text.substr(begin, colon - begin));
    if (colon == std::string_view::npos) break;
    begin = colon + 1;
  }
  std::span<const std::string_view> parts(part_storage.data(), count);

  SyncRef ref;
  ref.offset = offset;
  // A trailing all-digit part is the repetition index.
  if (parts.size() >= 3) {
    if (auto index = lexical::parse_index(parts.back())) {
      if (*index < 1) {
        return fail(error, "index " + quoted(parts.back()) + " in " + quoted(whole) +
                               " must be 1 or more");
      }
      ref.index = *index;
      parts = parts.first(parts.size() - 1);
    }
  }
  if (parts.size() == 3) {
    ref.block = std::string(parts[0]);
    ref.behaviour = std::string(parts[1]);
    ref.sync = std::string(parts[2]);
  } else if (parts.size() == 2) {
    ref.behaviour = std::string(parts[0]);
    ref.sync = std::string(parts[1]);
  } else {
    return fail(error, quoted(whole) + " has too many parts: expected [block:]behaviour:sync[:N]");
  }

  if (parts.size() == 3 && !lexical::is_identifier(ref.block)) {
    return fail(error, ref.block.empty() ? "missing block id in " + quoted(whole)
                                         : "bad block id " + quoted(ref.block) + " in " +
                                               quoted(whole));
  }
  if (ref.behaviour.empty()) return fail(error, "missing behaviour id in " + quoted(whole));
  if (!lexical::is_identifier(ref.behaviour)) {
    return fail(error, "bad behaviour id " + quoted(ref.behaviour) + " in " + quoted(whole));
  }
  if (ref.sync.empty()) return fail(error, "missing sync point in " + quoted(whole));
  if (!lexical::is_identifier(ref.sync)) {
    const std::size_t sign = ref.sync.find_first_of("+-");
    if (sign != std::string::npos && sign > 0 && lexical::is_identifier(ref.sync.substr(0, sign))) {
      return fail(error, "bad offset " + quoted(ref.sync.substr(sign)) + " in " + quoted(whole) +
                             ": expected +seconds or -seconds");
    }
    return fail(error, "bad sync point " + quoted(ref.sync) + " in " + quoted(whole));
  }

  TimeValue value;
  value.ref = std::move(ref);
  return value;
}

}  // namespace vagus::bml
