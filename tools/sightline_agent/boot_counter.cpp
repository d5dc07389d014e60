#include "boot_counter.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

namespace sightline::tools {
namespace {

core::Error io_error(const std::filesystem::path& p, const std::string& what) {
  return core::make_error(core::ErrorCode::kIo, p.string() + ": " + what);
}

core::Status sync_directory(const std::filesystem::path& dir) {
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0) return io_error(dir, std::string("cannot open: ") + std::strerror(errno));
  const int synced = ::fsync(dfd);
  const int e = errno;
  ::close(dfd);
  if (synced != 0) return io_error(dir, std::string("cannot sync: ") + std::strerror(e));
  return core::Ok{};
}

// An exclusive lock on a file for as long as it lives (two starts of one
// agent at once take different boots).
class FileLock {
 public:
  explicit FileLock(const std::filesystem::path& path)
      : fd_(::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644)) {
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) != 0) {
      ::close(fd_);
      fd_ = -1;
    }
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);  // releases the lock
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;
  bool held() const { return fd_ >= 0; }

 private:
  int fd_;
};

// Writes `text` to `path` durably: a temporary file beside it, fsync,
// rename over it, fsync of the directory.
core::Status write_durably(const std::filesystem::path& path, const std::string& text) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return io_error(tmp, std::string("cannot create: ") + std::strerror(errno));
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int e = errno;
      ::close(fd);
      return io_error(tmp, std::string("cannot write: ") + std::strerror(e));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    return io_error(tmp, std::string("cannot sync: ") + std::strerror(e));
  }
  if (::close(fd) != 0) return io_error(tmp, std::string("cannot close: ") + std::strerror(errno));
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    return io_error(path, std::string("cannot replace: ") + std::strerror(errno));
  }
  return sync_directory(path.parent_path().empty() ? "." : path.parent_path());
}

}  // namespace

core::Result<core::Boot> take_boot(const std::filesystem::path& dir, core::AgentId id) {
  std::error_code ec;
  if (std::filesystem::create_directories(dir, ec)) {
    // A directory made now must survive a crash with the counter in it.
    const std::filesystem::path parent = std::filesystem::absolute(dir, ec).parent_path();
    if (auto st = sync_directory(parent); !st) return st.error();
  }
  if (ec) return io_error(dir, "cannot create the state directory: " + ec.message());
  const std::string stem = "agent-" + std::to_string(id);
  const FileLock lock(dir / (stem + ".lock"));
  if (!lock.held()) {
    return io_error(dir / (stem + ".lock"), std::string("cannot lock: ") + std::strerror(errno));
  }
  const std::filesystem::path file = dir / (stem + ".boot");
  core::Boot boot = 0;
  if (std::filesystem::exists(file, ec)) {
    std::ifstream in(file, std::ios::binary);
    if (!in) return io_error(file, "cannot read the boot counter");
    std::string text;
    // A counter is a few digits: read at most a little more than that.
    char buf[32];
    in.read(buf, sizeof(buf));
    text.assign(buf, static_cast<std::size_t>(in.gcount()));
    if (!text.empty() && text.back() == '\n') text.pop_back();
    const bool digits = !text.empty() && text.size() <= 5 &&
                        text.find_first_not_of("0123456789") == std::string::npos;
    if (!digits || std::stoul(text) > core::kMaxBoot + 1ul) {
      return core::make_error(core::ErrorCode::kParse,
                              file.string() +
                                  ": not a boot counter (one decimal number from 0 to " +
                                  std::to_string(core::kMaxBoot) +
                                  "); restore it, or remove it only for a new mission");
    }
    const unsigned long n = std::stoul(text);
    if (n > core::kMaxBoot) {
      return core::make_error(core::ErrorCode::kLimitExceeded,
                              file.string() + ": every boot up to " +
                                  std::to_string(core::kMaxBoot) +
                                  " is used; start a new mission (new database) and remove it");
    }
    boot = static_cast<core::Boot>(n);
  } else if (ec) {
    return io_error(file, "cannot stat: " + ec.message());
  }
  if (auto st = write_durably(file, std::to_string(boot + 1) + "\n"); !st) return st.error();
  return boot;
}

core::Result<std::filesystem::path> default_state_dir() {
  if (const char* x = std::getenv("XDG_STATE_HOME"); x != nullptr && *x != '\0') {
    return std::filesystem::path(x) / "sightline";
  }
  if (const char* h = std::getenv("HOME"); h != nullptr && *h != '\0') {
    return std::filesystem::path(h) / ".local" / "state" / "sightline";
  }
  return core::make_error(core::ErrorCode::kInvalidArgument,
                          "no state directory: set --state-dir (neither XDG_STATE_HOME nor HOME "
                          "is set)");
}

}  // namespace sightline::tools
