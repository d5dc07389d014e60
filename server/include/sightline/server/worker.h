#pragma once

// A background thread that runs a loop until it is stopped: the Assigner's
// cycle and the StreamHub's ticks. The loop waits between rounds with
// sleep_until(), which returns early (false) once stop() is called, so
// stopping never waits out a period.
//
//   worker_.start([this] {
//     while (worker_.sleep_until(next)) { ...one round...; next += period; }
//   });
//   worker_.stop();  // in the owner's destructor, before its members go

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

namespace sightline::server {

class Worker {
 public:
  Worker() = default;
  ~Worker() { stop(); }
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  /// Runs `loop` on a new thread; a no-op while one runs.
  void start(std::function<void()> loop);
  /// Waits until `deadline`; false (at once) when stop() was called.
  bool sleep_until(std::chrono::steady_clock::time_point deadline);
  /// Wakes the loop and joins it; a no-op when not running. Not from the loop.
  void stop();

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool running_ = false;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace sightline::server
