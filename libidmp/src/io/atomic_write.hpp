#pragma once
// Private helper of the io writers: write to a unique temporary sibling, then rename over the target,
// so a reader (or a crash) never observes a half-written file.
#include <idmp/types.hpp>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <system_error>
#include <thread>
#include <unistd.h>

namespace idmp::io_detail {

/// Temporary name next to `path`, unique per process and thread (rename is atomic within a directory).
inline std::string temp_sibling(const std::string& path) {
  const auto tid = std::hash<std::thread::id>{}(std::this_thread::get_id());
  return path + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(tid % 1000000007u);
}

/// Renames tmp over path; on failure removes tmp and throws InvalidInput naming path.
inline void commit_temp(const std::string& tmp, const std::string& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InvalidInput("cannot write '" + path + "': rename failed");
  }
}

/// Removes a temporary file, ignoring errors (used on the failure path).
inline void discard_temp(const std::string& tmp) {
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
}

/// Writes `size` bytes to path atomically (temporary sibling, then rename). Throws InvalidInput naming
/// path if the file cannot be created or written (disk full); no partial file is ever left behind.
inline void write_bytes_atomic(const std::string& path, const void* data, std::size_t size) {
  const std::string tmp = temp_sibling(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InvalidInput("cannot write '" + path + "'");
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) {
      discard_temp(tmp);
      throw InvalidInput("cannot write '" + path + "' (disk full?)");
    }
  }
  commit_temp(tmp, path);
}

inline void write_text_atomic(const std::string& path, const std::string& text) {
  write_bytes_atomic(path, text.data(), text.size());
}

}  // namespace idmp::io_detail
