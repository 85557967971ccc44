// What the live sinks (RenderSink, RecordSink) share in answering <?vagus ...?> instructions.
// Internal to vagus_server_render.
#pragma once

#include <string>
#include <string_view>

#include "vagus/bml/warning.h"
#include "vagus/feedback.h"

namespace vagus::server::detail {

// A request that cannot be read is a PARSING_FAILURE; one that could not be carried out (no
// renderer, a full queue, already recording, a write or encoder error) is
// CANNOT_CREATE_BEHAVIOR.
inline std::string warning(std::string text,
                           bml::WarningType type = bml::WarningType::CannotCreateBehaviour) {
  return to_xml(Feedback{bml::Warning{"", type, std::move(text)}});
}

// Text that must stay inside one feedback line and one processing instruction.
inline bool printable_path(std::string_view path) {
  for (char c : path)
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
  return path.find("?>") == std::string_view::npos;
}

}  // namespace vagus::server::detail
