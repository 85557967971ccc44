// Status: the answer of an operation that may fail in a way its caller must tell a user about
// (a port taken, a refused path, a player that will not start). Ok, or a failure with a message
// in words. [[nodiscard]], so that a failure cannot be dropped by accident.
//
//   vagus::Status s = daemon.listen();
//   if (!s.ok()) { log(s.message()); return 2; }
//   return vagus::Status::failure("--token: " + why);
#pragma once

#include <string>
#include <utility>

namespace vagus {

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  static Status failure(std::string message) {
    Status s;
    s.failed_ = true;
    s.message_ = message.empty() ? "failed (no reason given)" : std::move(message);
    return s;
  }
  // Ok when `error` is empty: for an error kept as text (a stats field) that may be empty.
  static Status from_error(std::string error) {
    return error.empty() ? Status() : failure(std::move(error));
  }
  bool ok() const { return !failed_; }
  // Empty when ok.
  const std::string& message() const { return message_; }

 private:
  bool failed_ = false;
  std::string message_;
};

}  // namespace vagus
