#include "sightline/server/worker.h"

#include <utility>

namespace sightline::server {

void Worker::start(std::function<void()> loop) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (running_) return;
  running_ = true;
  stopping_ = false;
  thread_ = std::thread(std::move(loop));
}

bool Worker::sleep_until(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mutex_);
  return !cv_.wait_until(lock, deadline, [this] { return stopping_; });
}

void Worker::stop() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (!running_) return;
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
  const std::lock_guard<std::mutex> lock(mutex_);
  running_ = false;
}

}  // namespace sightline::server
