#include "static_files.h"

#include <cctype>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <string_view>
#include <system_error>

#include "vagus/http/request.h"

namespace vagus::http::detail {
namespace {

// The types served; any other file is refused (404), so a web root holding other things
// (sources, backups) does not publish them.
const char* static_content_type(const std::filesystem::path& file) {
  static const std::map<std::string, const char*> kTypes = {
      {".html", "text/html; charset=utf-8"},     {".htm", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},       {".json", "application/json"},
      {".map", "application/json"},              {".svg", "image/svg+xml"},
      {".png", "image/png"},                     {".ico", "image/x-icon"},
      {".jpg", "image/jpeg"},                    {".jpeg", "image/jpeg"},
      {".webp", "image/webp"},                   {".txt", "text/plain; charset=utf-8"},
      {".wasm", "application/wasm"},             {".woff2", "font/woff2"},
  };
  std::string ext = file.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const auto it = kTypes.find(ext);
  return it == kTypes.end() ? nullptr : it->second;
}

// Whether `path` is `root` or lies under it, component by component (both canonical).
bool inside(const std::filesystem::path& root, const std::filesystem::path& path) {
  auto r = root.begin(), p = path.begin();
  for (; r != root.end(); ++r, ++p) {
    if (p == path.end() || *r != *p) return false;
  }
  return true;
}

}  // namespace

StaticFile load_static(const std::string& root, std::string_view target, std::size_t max_bytes) {
  namespace fs = std::filesystem;
  StaticFile out;
  const auto decoded = percent_decode(target, false);
  if (!decoded) return out.status = 400, out;
  std::string_view rel(*decoded);
  rel.remove_prefix(1);  // the leading '/' (parse_request checked it)
  std::string relative = rel.empty() ? std::string("index.html") : std::string(rel);
  if (relative.find('\\') != std::string::npos) return out;
  fs::path path;
  std::string_view rest(relative);
  while (true) {
    const auto slash = rest.find('/');
    const std::string_view segment = rest.substr(0, slash);
    if (segment.empty() || segment.front() == '.') return out;
    path /= std::string(segment);
    if (slash == std::string_view::npos) break;
    rest.remove_prefix(slash + 1);
  }
  std::error_code ec;
  const fs::path base = fs::canonical(root, ec);
  if (ec) return out;
  const fs::path file = fs::canonical(base / path, ec);
  if (ec || !inside(base, file) || !fs::is_regular_file(file, ec)) return out;
  out.type = static_content_type(file);
  if (!out.type) return out;
  const auto size = fs::file_size(file, ec);
  if (ec) return out;
  if (size > max_bytes) return out.status = 403, out;
  std::ifstream in(file, std::ios::binary);
  if (!in) return out;
  out.body.resize(static_cast<std::size_t>(size));
  in.read(out.body.data(), static_cast<std::streamsize>(size));
  out.body.resize(static_cast<std::size_t>(in.gcount()));
  out.status = 200;
  return out;
}

}  // namespace vagus::http::detail
