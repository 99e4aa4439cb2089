// File-type and size checks shared by the io readers (see file_check.hpp).
#include "file_check.hpp"

#include <idmp/types.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace idmp::io_detail {

namespace fs = std::filesystem;

std::uintmax_t require_regular_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  auto bad = [&](const std::string& why) { return InvalidInput(path + ": cannot read " + what + ": " + why); };
  if (ec || !fs::exists(st)) throw bad("does not exist");
  if (fs::is_directory(st)) throw bad("is a directory");
  if (!fs::is_regular_file(st)) throw bad("is not a regular file");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw bad(ec.message());
  return size;
}

std::string read_small_file(const std::string& path, const std::string& what, std::uintmax_t max_bytes) {
  const std::uintmax_t size = require_regular_file(path, what);
  if (size > max_bytes)
    throw InvalidInput(path + ": " + what + " is " + std::to_string(size) + " bytes (more than the " +
                       std::to_string(max_bytes) + " this reader accepts)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInput(path + ": cannot open " + what);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InvalidInput(path + ": cannot read " + what + " (I/O error)");
  return text;
}

}  // namespace idmp::io_detail
