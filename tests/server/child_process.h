#pragma once

// A child process (a built binary) with its stdout on a pipe, for tests that
// need a real sightline-server or sightline-agent. Lines are read with a
// deadline (poll), never by sleeping. The test ends only the child it
// started, by its pid.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

extern char** environ;

namespace sightline::test {

class ChildProcess {
 public:
  /// Starts `binary` with `args`, stdout on a pipe, stderr to `stderr_file`;
  /// the environment (CYCLONEDDS_URI included) is inherited.
  ChildProcess(const std::string& binary, const std::vector<std::string>& args,
               const std::string& stderr_file) {
    int fds[2];
    if (pipe(fds) != 0) return;
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, stderr_file.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(binary.c_str()));
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int rc = posix_spawn(&pid, binary.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    close(fds[1]);
    if (rc != 0) {
      close(fds[0]);
      return;
    }
    pid_ = pid;
    out_ = fds[0];
  }
  ~ChildProcess() {
    if (pid_ > 0 && !exited_) {
      ::kill(pid_, SIGKILL);
      (void)wait_exit();
    }
    if (out_ >= 0) close(out_);
  }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }

  /// The next stdout line, or nullopt at the deadline or end of output.
  std::optional<std::string> read_line(std::chrono::steady_clock::time_point deadline) {
    for (;;) {
      const auto nl = buffer_.find('\n');
      if (nl != std::string::npos) {
        std::string line = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        return line;
      }
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
          deadline - std::chrono::steady_clock::now());
      if (left.count() <= 0 || out_ < 0) return std::nullopt;
      pollfd p{out_, POLLIN, 0};
      const int n = poll(&p, 1, static_cast<int>(left.count()));
      if (n <= 0) continue;  // timeout (checked above) or EINTR
      char chunk[4096];
      const ssize_t got = ::read(out_, chunk, sizeof(chunk));
      if (got <= 0) return std::nullopt;  // the child closed stdout
      buffer_.append(chunk, static_cast<std::size_t>(got));
    }
  }

  /// Reads lines until one starts with `prefix`; returns it, or nullopt.
  std::optional<std::string> wait_for_line(const std::string& prefix,
                                           std::chrono::steady_clock::time_point deadline) {
    while (auto line = read_line(deadline)) {
      if (line->rfind(prefix, 0) == 0) return line;
    }
    return std::nullopt;
  }

  /// Sends `signal` to this child only.
  bool signal(int sig) { return pid_ > 0 && !exited_ && ::kill(pid_, sig) == 0; }

  /// Waits for the child to end: its exit code, or -signal when killed.
  int wait_exit() {
    if (pid_ <= 0) return -1000;
    if (!exited_) {
      int status = 0;
      while (waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
      }
      exited_ = true;
      status_ = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    }
    return status_;
  }

 private:
  pid_t pid_ = -1;
  int out_ = -1;
  bool exited_ = false;
  int status_ = 0;
  std::string buffer_;
};

}  // namespace sightline::test
