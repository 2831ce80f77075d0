// Small pieces shared by the package's nodelets: the steady clock and the
// per-instance accounting of dropped frames for warnings and diagnostics.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <diagnostic_updater/diagnostic_updater.h>
#include <diagnostic_updater/update_functions.h>
#include <ros/console.h>
#include <ros/node_handle.h>
#include <stdexcept>
#include <xmlrpcpp/XmlRpcValue.h>

#include "hfr_egomotion/ros/conversions.h"

namespace hfr_egomotion
{
/// Steady clock (CLOCK_MONOTONIC) in nanoseconds: comparable across processes on one machine.
inline uint64_t steadyNs()
{
  return static_cast<uint64_t>(
      std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now().time_since_epoch()).count());
}

/// Typed parameter reading: reads ~name into `out` when it is set and returns whether it was.
/// A value of another type (a string where a number is expected, a real for an integer, a
/// number for a boolean) throws std::invalid_argument naming the parameter: it is never
/// replaced by the default silently. An integer is accepted for a real.
template <typename T>
bool readParam(const ros::NodeHandle& pnh, const std::string& name, T& out)
{
  XmlRpc::XmlRpcValue v;
  if (!pnh.getParam(name, v))
    return false;
  const auto t = v.getType();
  auto refuse = [&](const char* want) {
    throw std::invalid_argument("~" + name + " must be " + want + ", got '" + v.toXml() + "'");
  };
  if constexpr (std::is_same<T, double>::value)
  {
    if (t == XmlRpc::XmlRpcValue::TypeDouble)
      out = static_cast<double>(v);
    else if (t == XmlRpc::XmlRpcValue::TypeInt)
      out = static_cast<int>(v);
    else
      refuse("a number");
  }
  else if constexpr (std::is_same<T, int>::value)
  {
    if (t != XmlRpc::XmlRpcValue::TypeInt)
      refuse("an integer");
    out = static_cast<int>(v);
  }
  else if constexpr (std::is_same<T, bool>::value)
  {
    if (t != XmlRpc::XmlRpcValue::TypeBoolean)
      refuse("true or false");
    out = static_cast<bool>(v);
  }
  else
  {
    static_assert(std::is_same<T, std::string>::value, "readParam reads double, int, bool or std::string");
    if (t != XmlRpc::XmlRpcValue::TypeString)
      refuse("a string");
    out = static_cast<std::string>(v);
  }
  return true;
}

/// The last value and a window of the most recent ones (a ring of `capacity`): latencies and
/// update times for the diagnostics.
class RecentValues
{
public:
  explicit RecentValues(size_t capacity) : capacity_(capacity) {}
  void add(double v)
  {
    last_ = v;
    if (values_.size() < capacity_)
      values_.push_back(v);
    else
      values_[next_] = v;
    next_ = (next_ + 1) % capacity_;
  }
  /// Empties the window (the last value stays).
  void clear()
  {
    values_.clear();
    next_ = 0;
  }
  bool empty() const { return values_.empty(); }
  double last() const { return last_; }
  /// Median (the upper one of an even count) and mean of the window; 0 when it is empty.
  double median() const
  {
    if (values_.empty())
      return 0.0;
    std::vector<double> v = values_;
    std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
    return v[v.size() / 2];
  }
  double mean() const
  {
    double m = 0.0;
    for (double x : values_)
      m += x / static_cast<double>(values_.size());
    return m;
  }

private:
  size_t capacity_;
  std::vector<double> values_;
  size_t next_ = 0;
  double last_ = 0.0;
};

/// Input and output rate statuses of a stage, expected within [min, max] Hz, named after the
/// stage ("gradients input rate"): two stages in one manager are told apart.
struct RateDiagnostics
{
  RateDiagnostics(double min_hz, double max_hz, diagnostic_updater::Updater& updater, const std::string& stage)
    : min(min_hz)
    , max(max_hz)
    , in(diagnostic_updater::FrequencyStatusParam(&min, &max), stage + " input rate")
    , out(diagnostic_updater::FrequencyStatusParam(&min, &max), stage + " output rate")
  {
    updater.add(in);
    updater.add(out);
  }
  double min, max;  // read through pointers by the statuses: declared first, never moved
  diagnostic_updater::FrequencyStatus in, out;
};

/// Frames dropped, by reason, with a warning throttled per instance (ROS_WARN_THROTTLE's
/// throttle is shared by every instance in a process, so two nodelets would mute each other).
class DropCounter
{
public:
  explicit DropCounter(std::string who) : who_(std::move(who)) {}

  void drop(const std::string& reason, const std::string& detail)
  {
    ++dropped_[reason];
    warn("dropped a frame: " + reason + ": " + detail);
  }

  /// A warning at most every 5 s from this instance.
  void warn(const std::string& message)
  {
    const uint64_t now = steadyNs();
    if (last_warning_ns_ == 0 || now - last_warning_ns_ >= 5000000000ULL)
    {
      last_warning_ns_ = now;
      ROS_WARN_STREAM("hfr_egomotion " << who_ << ": " << message);
    }
  }

  uint64_t total() const
  {
    uint64_t n = 0;
    for (const auto& d : dropped_)
      n += d.second;
    return n;
  }

  /// WARN summary when frames were dropped, OK otherwise, and one value per reason.
  void report(diagnostic_updater::DiagnosticStatusWrapper& stat) const
  {
    const uint64_t n = total();
    if (n > 0)
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "%lu frames dropped", static_cast<unsigned long>(n));
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
    for (const auto& d : dropped_)
      stat.add("dropped: " + d.first, d.second);
  }

private:
  std::string who_;
  std::map<std::string, uint64_t> dropped_;
  uint64_t last_warning_ns_ = 0;
};
}  // namespace hfr_egomotion
