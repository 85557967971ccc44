// libFuzzer target: the HTTP server's request reader (Beast's parser under the server's
// limits) and the trust rules every request passes, on arbitrary bytes, delivered in two
// pieces as a socket may deliver them.
// fuzz-link: vagus_http
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "vagus/http/request.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace vagus::http;
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const std::size_t split = size == 0 ? 0 : data[0] % (size + 1);
  const HttpOptions defaults;
  RequestReader reader(defaults.max_header_bytes, defaults.max_body_bytes);
  std::string pending;
  for (const std::string_view piece : {bytes.substr(0, split), bytes.substr(split)}) {
    pending.append(piece);
    pending.erase(0, reader.feed(pending));
  }
  if (reader.header_done() && !reader.failed()) {
    HttpOptions options;
    options.token = "fuzz-token";
    options.allow_hosts = {"face.lan"};
    options.allow_origins = {"http://localhost:3000"};
    (void)screen_request(reader.request(), options, 7580);
    const Target target = split_target(sv(reader.request().target()));
    (void)parse_query(target.query);
    (void)percent_decode(target.path, false);
  }
  return 0;
}
