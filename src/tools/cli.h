// Small command-line parser shared by the tools: --key value and --flag options, positional
// arguments, a usage text, and clear errors for unknown options or bad numbers.
#pragma once

#include <algorithm>
#include <cstdlib>
#include <iostream>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <unistd.h>

namespace hfr_egomotion
{
namespace cli
{
class Args
{
public:
  /// `flags`: options without a value; every other --option takes one value.
  Args(int argc, char** argv, const std::set<std::string>& valued, const std::set<std::string>& flags)
  {
    for (int i = 1; i < argc; ++i)
    {
      const std::string a = argv[i];
      // NAME:=VALUE is ROS's remapping syntax: roslaunch appends __name:= and __log:= to a node's
      // arguments (launch/learn_basis.launch runs learn_basis as a node). The tools take none.
      if (a.find(":=") != std::string::npos)
        continue;
      if (a == "-h" || a == "--help")
      {
        help_ = true;
        continue;
      }
      if (a.rfind("--", 0) == 0)
      {
        const std::string key = a.substr(2);
        if (flags.count(key))
        {
          values_[key] = "1";
        }
        else if (valued.count(key))
        {
          if (i + 1 >= argc)
            throw std::invalid_argument("option --" + key + " needs a value");
          values_[key] = argv[++i];
        }
        else
        {
          throw std::invalid_argument("unknown option --" + key);
        }
      }
      else
      {
        positional_.push_back(a);
      }
    }
  }
  bool help() const { return help_; }
  bool has(const std::string& k) const { return values_.count(k) > 0; }
  std::string str(const std::string& k, const std::string& def = "") const
  {
    auto it = values_.find(k);
    return it == values_.end() ? def : it->second;
  }
  double num(const std::string& k, double def) const
  {
    if (!has(k))
      return def;
    const std::string v = str(k);
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0')
      throw std::invalid_argument("option --" + k + " expects a number, got '" + v + "'");
    return d;
  }
  int integer(const std::string& k, int def) const
  {
    const double d = num(k, def);
    if (d != static_cast<int>(d))
      throw std::invalid_argument("option --" + k + " expects an integer");
    return static_cast<int>(d);
  }
  const std::vector<std::string>& positional() const { return positional_; }

private:
  bool help_ = false;
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

/// Parses "A:B" (inclusive) into [a, b]; a missing side keeps the default.
inline void parseRange(const std::string& s, int& a, int& b)
{
  const auto colon = s.find(':');
  if (colon == std::string::npos)
    throw std::invalid_argument("frame range must be A:B, got '" + s + "'");
  if (colon > 0)
    a = std::stoi(s.substr(0, colon));
  if (colon + 1 < s.size())
    b = std::stoi(s.substr(colon + 1));
  if (a < 0 || b < a)
    throw std::invalid_argument("invalid frame range '" + s + "'");
}

/// The inclusive frame range of option `key` ("A:B", default all) of a sequence of `size`
/// frames, clipped to it; at least `min_frames` frames or std::invalid_argument.
inline void frameRange(const Args& args, const std::string& key, int size, int& a, int& b, int min_frames = 2)
{
  a = 0;
  b = size - 1;
  if (args.has(key))
    parseRange(args.str(key), a, b);
  b = std::min(b, size - 1);
  if (b - a + 1 < min_frames)
    throw std::invalid_argument("need at least " + std::to_string(min_frames) + " frames in the range of --" + key);
}

/// Progress line on stderr (throttled to whole percent steps).
class Progress
{
public:
  Progress(std::string what, int total) : what_(std::move(what)), total_(total) {}
  void update(int done)
  {
    int pct = total_ > 0 ? (100 * done) / total_ : 100;
    // A log file gets a line per 10%, a terminal a redrawn bar per percent.
    if (!tty_)
      pct -= pct % 10;
    if (pct == last_)
      return;
    last_ = pct;
    const int bar = pct / 5;
    std::cerr << (tty_ ? "\r" : "") << what_ << " [" << std::string(static_cast<size_t>(bar), '#')
              << std::string(static_cast<size_t>(20 - bar), '.') << "] " << pct << "% (" << done << "/" << total_
              << ")" << (tty_ ? "" : "\n") << std::flush;
    if (tty_ && done >= total_)
      std::cerr << "\n";
  }

private:
  std::string what_;
  int total_;
  int last_ = -1;
  bool tty_ = isatty(2) != 0;
};
}  // namespace cli
}  // namespace hfr_egomotion
