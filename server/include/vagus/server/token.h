// The BML port's token (docs/DAEMON.md, "Token and protected mode"): where the daemon leaves
// it for local clients, how clients find it, and how it is compared.
//
//   std::string path = vagus::server::token_file_path(7500);  // $XDG_RUNTIME_DIR/vagus/token-7500
//   std::string token = vagus::server::find_client_token("", 7500);  // --token, VAGUS_TOKEN, file
//   if (!token.empty()) send(vagus::server::auth_line(token));
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "vagus/status.h"

namespace vagus::server {

// Longest token accepted (--token, --token-file, the auth line): a token is a short secret,
// and the daemon reads the auth line before anything else, so it bounds that read too.
inline constexpr std::size_t kMaxTokenBytes = 256;
// Random bytes behind `--token auto` (printed as twice as many hex digits): 192 bits.
inline constexpr std::size_t kAutoTokenBytes = 24;
inline constexpr const char* kAutoToken = "auto";
inline constexpr const char* kTokenEnvironment = "VAGUS_TOKEN";

// Ok, or why `token` cannot be used: 1..kMaxTokenBytes characters of [A-Za-z0-9._~-], so that
// it goes into a URL (?token=) and a processing instruction unescaped.
Status check_token(std::string_view token);

// Random token of kAutoTokenBytes from /dev/urandom, as lowercase hex; "" if none could be read.
std::string generate_token();

// Equal without an early exit, so that the time taken does not tell how much of a guess was
// right (the length may show).
bool tokens_equal(std::string_view a, std::string_view b);

// Where the daemon on `bmlPort` leaves its token: $XDG_RUNTIME_DIR/vagus/token-PORT, or
// without XDG_RUNTIME_DIR $HOME/.cache/vagus/token-PORT; "" when neither is set.
std::string token_file_path(std::uint16_t bmlPort);

// Creates `path` with mode 0600 (O_EXCL, O_NOFOLLOW) in a 0700 directory owned by this user,
// holding `token` and a newline. A stale file of an earlier instance on the same port is
// replaced. Ok, or what failed.
Status write_token_file(const std::string& path, std::string_view token);

// The first line of `path` (a token file), trimmed; "" and `error` set when it cannot be read
// or holds no valid token.
std::string read_token_file(const std::string& path, std::string* error = nullptr);

// A client's token: `given` if not empty, else $VAGUS_TOKEN, else the per-port file of the
// daemon on `bmlPort` when it can be read; "" when none (an open loopback daemon).
std::string find_client_token(std::string_view given, std::uint16_t bmlPort);

// The first line a client sends when a token is in force.
std::string auth_line(std::string_view token);

// Why a non-loopback bind without a token does not start (protected mode), and how to give one.
std::string protected_mode_refusal(const std::string& bindAddress);

// True for 127.0.0.0/8, ::1 and ::ffff:127.0.0.0/104; false for anything else, names included.
bool is_loopback_address(const std::string& address);

}  // namespace vagus::server
