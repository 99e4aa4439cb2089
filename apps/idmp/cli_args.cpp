// Option parsing for the idmp subcommands (see cli_args.hpp).
#include "cli_args.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

namespace idmp::cli {

std::optional<double> to_double(const std::string& s) {
  double v = 0.0;
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') ++b;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) return std::nullopt;
  return v;
}

ParsedArgs::ParsedArgs(const std::vector<std::string>& args, std::string command,
                       const std::vector<OptionSpec>& options, const std::vector<std::string>& positionals)
    : command_(std::move(command)) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      help_ = true;
      return;
    }
    if (a.rfind("--", 0) != 0 || a.size() == 2) {
      if (positional_.size() >= positionals.size()) fail("unexpected argument '" + a + "'");
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2);
    std::optional<std::string> inline_value;
    if (const auto eq = name.find('='); eq != std::string::npos) {
      inline_value = name.substr(eq + 1);
      name = name.substr(0, eq);
    }
    const OptionSpec* spec = nullptr;
    for (const auto& o : options)
      if (o.name == name) spec = &o;
    if (!spec) fail("unknown option '--" + name + "' (see 'idmp help')");
    if (values_.count(name) && !spec->repeatable) fail("--" + name + " given twice");
    if (!spec->takes_value) {
      if (inline_value) fail("--" + name + " takes no value");
      values_[name].push_back("");
      continue;
    }
    if (!inline_value) {
      if (i + 1 >= args.size()) fail("--" + name + ": missing value");
      inline_value = args[++i];
    }
    values_[name].push_back(*inline_value);
  }
  if (positional_.size() < positionals.size()) fail("missing " + positionals[positional_.size()] + " argument");
}

void ParsedArgs::fail(const std::string& what) const { throw InvalidInput(command_ + ": " + what); }

std::optional<std::string> ParsedArgs::get(const std::string& name) const {
  const auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second.back();
}

std::string ParsedArgs::require(const std::string& name) const {
  const auto v = get(name);
  if (!v) fail("--" + name + " is required");
  if (v->empty()) fail("--" + name + ": empty value");
  return *v;
}

std::vector<std::string> ParsedArgs::all(const std::string& name) const {
  const auto it = values_.find(name);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::optional<double> ParsedArgs::get_double(const std::string& name) const {
  const auto s = get(name);
  if (!s) return std::nullopt;
  const auto v = to_double(*s);
  if (!v) fail("--" + name + ": expected a number, got '" + *s + "'");
  return v;
}

std::optional<long> ParsedArgs::get_int(const std::string& name, long lo, long hi) const {
  const auto s = get(name);
  if (!s) return std::nullopt;
  long v = 0;
  const auto r = std::from_chars(s->data(), s->data() + s->size(), v);
  if (r.ec != std::errc() || r.ptr != s->data() + s->size() || v < lo || v > hi)
    fail("--" + name + ": expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + *s +
         "'");
  return v;
}

std::optional<std::vector<double>> ParsedArgs::get_doubles(const std::string& name, std::size_t count) const {
  const auto s = get(name);
  if (!s) return std::nullopt;
  std::vector<double> out;
  std::stringstream ss(*s);
  for (std::string tok; std::getline(ss, tok, ',');) {
    const auto v = to_double(tok);
    if (!v) fail("--" + name + ": expected comma-separated numbers, got '" + *s + "'");
    out.push_back(*v);
  }
  if (count && out.size() != count)
    fail("--" + name + ": expected " + std::to_string(count) + " comma-separated numbers, got '" + *s + "'");
  return out;
}

std::optional<std::array<double, 6>> get_base_pose(const ParsedArgs& a, const std::string& name) {
  const auto v = a.get_doubles(name, 0);  // non-finite values fail here (to_double)
  if (!v) return std::nullopt;
  if (v->size() != 3 && v->size() != 6) a.fail("--" + name + ": expected x,y,z or x,y,z,roll,pitch,yaw");
  std::array<double, 6> pose{};
  std::copy(v->begin(), v->end(), pose.begin());
  return pose;
}

}  // namespace idmp::cli
