#pragma once
// Running the CLI from tests: the exit code, stderr captured through a file, and summary.json parsed.
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace idmp::test {

/// Runs `command` with stdout discarded and stderr written to err_path; returns the exit code (-1 if it
/// did not exit normally) and, if err is given, what it wrote to stderr.
inline int run_capturing_stderr(const std::string& command, const std::string& err_path, std::string* err = nullptr) {
  const int st = std::system((command + " >/dev/null 2>" + err_path).c_str());
  if (err) {
    std::ifstream in(err_path);
    *err = std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/// The first line of a text file (a CSV header), empty if unreadable.
inline std::string first_line(const std::string& path) {
  std::ifstream in(path);
  std::string l;
  std::getline(in, l);
  return l;
}

inline nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

}  // namespace idmp::test
