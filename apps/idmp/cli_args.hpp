#pragma once
// Minimal option parser for the `idmp` subcommands: "--name value" or "--name=value", flags, repeatable
// options and positionals. Every mistake becomes one InvalidInput line naming the option, so the
// commands never have to validate argument syntax themselves.
#include <idmp/types.hpp>

#include <array>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace idmp::cli {

struct OptionSpec {
  std::string name;       ///< without the leading "--"
  bool takes_value = true;
  bool repeatable = false;
};

/// Parsed arguments of one command. Not thread-safe (plain value type, used on the main thread).
class ParsedArgs {
 public:
  /// `command` prefixes errors ("idmp run"); `positionals` names the required positional arguments.
  ParsedArgs(const std::vector<std::string>& args, std::string command, const std::vector<OptionSpec>& options,
             const std::vector<std::string>& positionals);

  const std::string& positional(std::size_t i) const { return positional_.at(i); }
  bool has(const std::string& name) const { return values_.count(name) > 0; }
  std::optional<std::string> get(const std::string& name) const;
  std::string require(const std::string& name) const;  ///< throws "idmp run: --out is required"
  std::vector<std::string> all(const std::string& name) const;

  std::optional<double> get_double(const std::string& name) const;
  /// Integer option in [lo, hi].
  std::optional<long> get_int(const std::string& name, long lo, long hi) const;
  /// Comma-separated numbers, exactly `count` of them (0 = any number).
  std::optional<std::vector<double>> get_doubles(const std::string& name, std::size_t count) const;

  [[noreturn]] void fail(const std::string& what) const;  ///< throws "COMMAND: what"
  bool help() const { return help_; }

 private:
  std::string command_;
  std::vector<std::string> positional_;
  std::map<std::string, std::vector<std::string>> values_;
  bool help_ = false;
};

/// A robot base pose option "x,y,z[,roll,pitch,yaw]" (metres, radians; the angles default to 0), or
/// nullopt when the option is absent. Any other count or a non-finite value fails naming the option.
std::optional<std::array<double, 6>> get_base_pose(const ParsedArgs& a, const std::string& name = "base");

/// Parses a whole decimal number (no trailing text) or returns nullopt.
std::optional<double> to_double(const std::string& s);

}  // namespace idmp::cli
