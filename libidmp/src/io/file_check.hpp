#pragma once
// Private helper of the io readers: look at what a path is before opening it, so a directory, a device
// (/dev/zero), a FIFO or a multi-GB file of the wrong kind is a one-line error naming the file instead
// of an opaque stream error, a hang or an out-of-memory.
#include <cstdint>
#include <string>

namespace idmp::io_detail {

/// Upper bound for the small JSON files read whole (configs, intrinsics, scenarios): real ones are a
/// few KB, so anything this large is the wrong file, not a config.
inline constexpr std::uintmax_t kMaxJsonFileBytes = std::uintmax_t{16} << 20;
/// Upper bound for a mesh file, which is read whole: 1 GiB is ~40M triangles of binary PLY, far more
/// than a simulator scene needs; it also keeps pseudo-files such as /proc/kcore out.
inline constexpr std::uintmax_t kMaxMeshFileBytes = std::uintmax_t{1} << 30;

/// Size in bytes of `path` if it is a regular file (symlinks followed). Otherwise throws InvalidInput
/// "PATH: cannot read WHAT: does not exist | is a directory | is not a regular file".
std::uintmax_t require_regular_file(const std::string& path, const std::string& what);

/// The whole content of a regular file of at most max_bytes; errors as require_regular_file, plus
/// "PATH: WHAT is N bytes (more than the M this reader accepts)".
std::string read_small_file(const std::string& path, const std::string& what, std::uintmax_t max_bytes);

}  // namespace idmp::io_detail
