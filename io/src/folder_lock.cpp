#include "cellfield/io/folder_lock.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

#include "cellfield/io/error.hpp"

namespace cellfield::io {

namespace {

// The holder's record: "<pid> <command>\n", written after the lock is taken.
std::string read_holder(int fd) {
  char buf[128] = {};
  const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
  std::string s = n > 0 ? std::string(buf, std::size_t(n)) : std::string();
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

}  // namespace

FolderLock::FolderLock(const std::string& dir, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw Error(fmt::format("{}: cannot create output folder: {}", dir, ec.message()), ExitCode::runtime);
  const std::string path = (fs::path(dir) / kFileName).string();
  // O_CLOEXEC: child processes (sweep's runs) do not inherit the lock.
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0)
    throw Error(fmt::format("{}: cannot open the output folder's lock file: {}", path, std::strerror(errno)),
                ExitCode::runtime);
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno == EINTR) continue;
    const int err = errno;
    std::string holder = err == EWOULDBLOCK ? read_holder(fd_) : std::string();
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK)
      throw Error(fmt::format("{}: cannot lock the output folder: {}", path, std::strerror(err)), ExitCode::runtime);
    // "cellfield run (pid 123)"; a holder that has not written its record yet:
    // "another process".
    std::string who = "another process";
    if (!holder.empty()) {
      const auto sp = holder.find(' ');
      who = sp == std::string::npos ? fmt::format("another process (pid {})", holder)
                                    : fmt::format("cellfield {} (pid {})", holder.substr(sp + 1), holder.substr(0, sp));
    }
    throw Error(
        fmt::format("output folder '{}' is in use by {}: one writer "
                    "per folder; wait for it to end, "
                    "stop it, or choose another --out",
                    dir, who));
  }
  const std::string me = fmt::format("{} {}\n", long(::getpid()), what);
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != ssize_t(me.size())) {
    // The lock holds without the record; only the message of a refused writer
    // is poorer.
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the lock
}

}  // namespace cellfield::io
