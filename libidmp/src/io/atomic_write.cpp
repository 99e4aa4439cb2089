// Atomic, durable file replacement (see atomic_write.hpp). POSIX only: rename(2) is atomic within a
// directory, and the file and then the directory entry are fsynced so the rename survives a power loss.
#include "atomic_write.hpp"

#include <idmp/types.hpp>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <functional>
#include <sys/types.h>
#include <thread>
#include <unistd.h>

namespace idmp::io_detail {

namespace fs = std::filesystem;

namespace {

// fsync of an existing file or directory by path; false (errno set) on failure.
bool fsync_path(const std::string& p, bool directory) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC | (directory ? O_DIRECTORY : 0));
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  const int saved = errno;
  ::close(fd);
  errno = saved;
  return ok;
}

std::string parent_dir(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.size() <= 19 && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

}  // namespace

std::string temp_sibling(const std::string& path) {
  const auto tid = std::hash<std::thread::id>{}(std::this_thread::get_id());
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(tid % 1000000007u);
}

void discard_temp(const std::string& tmp) {
  std::error_code ec;
  fs::remove(tmp, ec);
}

std::size_t remove_stale_temps(const std::string& path) {
  const std::string prefix = fs::path(path).filename().string() + ".tmp.";
  std::size_t removed = 0;
  std::error_code ec;
  for (fs::directory_iterator it(parent_dir(path), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = name.substr(prefix.size());  // "<pid>.<tid>"
    const auto dot = rest.find('.');
    if (dot == std::string::npos || !all_digits(rest.substr(0, dot)) || !all_digits(rest.substr(dot + 1))) continue;
    const long long pid = std::stoll(rest.substr(0, dot));
    // kill(pid, 0) probes existence without signalling; EPERM means alive under another user.
    if (pid <= 0 || pid > 0x7fffffff || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

void commit_temp(const std::string& tmp, const std::string& path) {
  if (!fsync_path(tmp, false)) {
    const std::string why = std::strerror(errno);
    discard_temp(tmp);
    throw InvalidInput("cannot write '" + path + "': fsync failed (" + why + ")");
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    discard_temp(tmp);
    throw InvalidInput("cannot write '" + path + "': rename failed (" + ec.message() + ")");
  }
  // The rename is only durable once the directory entry is on disk. Some file systems cannot fsync a
  // directory (EINVAL); the data itself is already synced there, so that case is not an error.
  if (!fsync_path(parent_dir(path), true) && errno != EINVAL)
    throw InvalidInput("cannot write '" + path + "': fsync of its directory failed (" + std::strerror(errno) + ")");
}

void write_bytes_atomic(const std::string& path, const void* data, std::size_t size) {
  const std::string tmp = temp_sibling(path);
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InvalidInput("cannot write '" + path + "': " + std::strerror(errno));
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t w = ::write(fd, p, left);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      const std::string why = w < 0 ? std::strerror(errno) : "short write";
      ::close(fd);
      discard_temp(tmp);
      throw InvalidInput("cannot write '" + path + "': " + why + " (disk full?)");
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  if (::close(fd) != 0) {
    discard_temp(tmp);
    throw InvalidInput("cannot write '" + path + "': " + std::strerror(errno) + " (disk full?)");
  }
  commit_temp(tmp, path);
  remove_stale_temps(path);
}

}  // namespace idmp::io_detail
