#include "vagus/server/prepare_pool.h"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <exception>
#include <utility>

namespace vagus::server {

PreparePool::PreparePool(PreparePoolOptions options, Prepare prepare, Done done)
    : options_(options), prepare_(std::move(prepare)), done_(std::move(done)) {
  const std::size_t n = std::max<std::size_t>(1, options_.workers);
  workers_.reserve(n);
  for (std::size_t i = 0; i < n; ++i) workers_.emplace_back([this] { work(); });
}

PreparePool::~PreparePool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    jobs_.clear();
  }
  cv_.notify_all();
  for (auto& w : workers_) w.join();
}

bool PreparePool::submit(ClientId client, std::string xml) {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ || jobs_.size() >= options_.maxQueued) return false;
    jobs_.push_back({client, std::move(xml)});
  }
  cv_.notify_one();
  return true;
}

std::size_t PreparePool::queued() const {
  std::lock_guard lock(mutex_);
  return jobs_.size();
}

void PreparePool::work() {
  // Per-thread on Linux: only this worker is lowered.
  if (options_.niceness != 0)
    ::setpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid)), options_.niceness);
  while (true) {
    Job job;
    {
      std::unique_lock lock(mutex_);
      cv_.wait(lock, [this] { return stopping_ || !jobs_.empty(); });
      if (jobs_.empty()) return;  // stopping
      job = std::move(jobs_.front());
      jobs_.pop_front();
    }
    Result result;
    result.client = job.client;
    // No thread dies on input: whatever escapes preparation is the client's warning.
    try {
      result.document = prepare_(job.xml);
    } catch (const std::exception& e) {
      result.error = e.what();
    } catch (...) {
      result.error = "unknown error";
    }
    job.xml = {};
    try {
      done_(std::move(result));
    } catch (...) {
      // The hand-over itself failed (out of memory): nothing more can be done for this job.
    }
  }
}

}  // namespace vagus::server
