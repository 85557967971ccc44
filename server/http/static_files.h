// The web panel's files (HttpOptions::web_root), read for a request path under rules that let
// nothing outside the root be reached or probed. Internal to vagus_http.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace vagus::http::detail {

struct StaticFile {
  int status = 404;
  const char* type = nullptr;
  std::string body;
};

// The file for a request path under `root`. Refused (404, never saying why, so nothing
// outside the root can be probed): '..' or '.' segments, hidden names (a leading '.'),
// empty segments (an absolute path after the first '/'), backslashes, anything whose
// canonical path (symlinks resolved) leaves the canonical root, directories, other types.
// A malformed %-escape or a NUL is 400; a file over `max_bytes` is 403.
StaticFile load_static(const std::string& root, std::string_view target, std::size_t max_bytes);

}  // namespace vagus::http::detail
