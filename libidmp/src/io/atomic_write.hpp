#pragma once
// Private helper of the io writers: write to a unique temporary sibling, fsync it, rename it over the
// target and fsync the directory, so a reader (or a crash, or a power loss) sees either the old file
// or the complete new one, never a half-written file.
#include <cstddef>
#include <string>

namespace idmp::io_detail {

/// Temporary name next to `path`, unique per process and thread (rename is atomic within a directory):
/// "PATH.tmp.<pid>.<tid>".
std::string temp_sibling(const std::string& path);

/// Makes tmp durable (fsync), renames it over path and fsyncs the directory. On failure removes tmp and
/// throws InvalidInput naming path.
void commit_temp(const std::string& tmp, const std::string& path);

/// Removes a temporary file, ignoring errors (used on the failure path).
void discard_temp(const std::string& tmp);

/// Removes "PATH.tmp.<pid>.<tid>" files whose process no longer exists (a save killed before its
/// rename). Temporaries of live processes, including this one, are in use and kept (so is one whose pid
/// has since been reused by an unrelated process, until that one exits). Returns the count.
std::size_t remove_stale_temps(const std::string& path);

/// Writes `size` bytes to path atomically and durably (temporary sibling, fsync, rename, fsync of the
/// directory), then removes temporaries of the same target left by killed saves (remove_stale_temps;
/// not done per depth PNG, whose directories hold thousands of files). Throws InvalidInput naming path if the file cannot be created or written (disk full);
/// no partial file is ever left behind.
void write_bytes_atomic(const std::string& path, const void* data, std::size_t size);

inline void write_text_atomic(const std::string& path, const std::string& text) {
  write_bytes_atomic(path, text.data(), text.size());
}

}  // namespace idmp::io_detail
