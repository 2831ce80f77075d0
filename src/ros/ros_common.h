// Small pieces shared by the package's nodelets: the steady clock and the
// per-instance accounting of dropped frames for warnings and diagnostics.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <diagnostic_updater/diagnostic_updater.h>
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
  double median() const { return quantile(0.5); }
  /// The q-quantile of the window (q in [0, 1]: 0.5 is median()); 0 when it is empty.
  double quantile(double q) const
  {
    if (values_.empty())
      return 0.0;
    std::vector<double> v = values_;
    const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())));
    std::nth_element(v.begin(), v.begin() + static_cast<long>(k), v.end());
    return v[k];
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

/// The name a nodelet's diagnostics carry before each status's own ("egomotion: input rate"):
/// the stage's name in the nodelet's namespace ("cam1/egomotion" for a nodelet under /cam1), so
/// that two stages, or two cameras' chains, in one manager are told apart. Returned with a
/// leading '/', which diagnostic_updater::Updater takes off (it expects a node's name).
inline std::string diagnosticsName(const ros::NodeHandle& pnh, const std::string& stage)
{
  const std::string& ns = pnh.getNamespace();  // the nodelet's private namespace: "/cam1/egomotion"
  const size_t slash = ns.rfind('/');
  std::string parent = slash == std::string::npos ? "" : ns.substr(0, slash);
  if (!parent.empty() && parent[0] == '/')
    parent.erase(0, 1);
  return "/" + (parent.empty() ? stage : parent + "/" + stage);
}

/// A rate status over the last `window` diagnostics runs, in ROS time (the recording's time in a
/// replay with --clock), expected within [min, max] Hz with a 10% tolerance. Unlike
/// diagnostic_updater's FrequencyStatus, the window starts again when time goes back (a bag
/// loop, a /clock reset: a negative window otherwise) and does not start before the clock has
/// (under simulated time, before the first /clock: a window reaching back to t = 0 otherwise).
class RateStatus : public diagnostic_updater::DiagnosticTask
{
public:
  RateStatus(const std::string& name, const double& min_hz, const double& max_hz, size_t window = 5)
    : DiagnosticTask(name), min_(min_hz), max_(max_hz), window_(window)
  {
  }

  void tick()
  {
    std::lock_guard<std::mutex> lock(mutex_);
    ++count_;
  }

  void run(diagnostic_updater::DiagnosticStatusWrapper& stat) override
  {
    std::lock_guard<std::mutex> lock(mutex_);
    const ros::Time now = ros::Time::now();
    if (now.isZero())
      history_.clear();  // no clock yet
    else if (!history_.empty() && now < history_.back().first)
    {
      history_.clear();
      ++restarts_;
    }
    if (!now.isZero())
      history_.emplace_back(now, count_);
    while (history_.size() > window_ + 1)
      history_.erase(history_.begin());
    const double seconds = history_.empty() ? 0.0 : (now - history_.front().first).toSec();
    const uint64_t events = history_.empty() ? 0 : count_ - history_.front().second;
    if (now.isZero())
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "no clock yet");
    else if (seconds <= 0.0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, restarts_ > 0 ? "window restarted (time went back)"
                                                                       : "window starting");
    else if (events == 0)
      stat.summary(diagnostic_msgs::DiagnosticStatus::ERROR, "no events in the window");
    else if (events / seconds < min_ * 0.9)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "frequency too low");
    else if (events / seconds > max_ * 1.1)
      stat.summary(diagnostic_msgs::DiagnosticStatus::WARN, "frequency too high");
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "desired frequency met");
    stat.add("events in window", events);
    stat.add("events since startup", count_);
    stat.add("duration of window (s)", seconds);
    stat.add("actual frequency (Hz)", seconds > 0.0 ? events / seconds : 0.0);
    stat.add("minimum acceptable frequency (Hz)", min_);
    stat.add("maximum acceptable frequency (Hz)", max_);
    stat.add("window restarts (time went back)", restarts_);
  }

private:
  const double& min_;
  const double& max_;
  size_t window_;
  std::mutex mutex_;
  uint64_t count_ = 0, restarts_ = 0;
  std::vector<std::pair<ros::Time, uint64_t>> history_;  // (time of a run, events by then)
};

/// Input and output rate statuses of a stage, expected within [min, max] Hz.
struct RateDiagnostics
{
  RateDiagnostics(double min_hz, double max_hz, diagnostic_updater::Updater& updater)
    : min(min_hz), max(max_hz), in("input rate", min, max), out("output rate", min, max)
  {
    updater.add(in);
    updater.add(out);
  }
  double min, max;  // read by reference by the statuses: declared first, never moved
  RateStatus in, out;
};

/// The updater of a stage's diagnostics, named by diagnosticsName, published every 0.5 s of
/// steady time (a stalled camera is worth reporting, and a jump back of ROS time must not stop
/// them: Updater::update() waits until ROS time reaches its next scheduled time, which a jump
/// back puts in the future), and on the stage's own calls to update().
inline ros::SteadyTimer diagnosticsTimer(ros::NodeHandle& nh, diagnostic_updater::Updater& updater)
{
  return nh.createSteadyTimer(ros::WallDuration(0.5),
                              [&updater](const ros::SteadyTimerEvent&) { updater.force_update(); });
}

/// Frames dropped, by reason, with a warning throttled per instance (ROS_WARN_THROTTLE's
/// throttle is shared by every instance in a process, so two nodelets would mute each other).
/// The status is WARN while frames were dropped in the last kRecentSeconds (steady time), so it
/// clears once the input has recovered; the totals are its values.
class DropCounter
{
public:
  static constexpr double kRecentSeconds = 10.0;

  explicit DropCounter(std::string who) : who_(std::move(who)) {}

  void drop(const std::string& reason, const std::string& detail)
  {
    ++dropped_[reason];
    const uint64_t now = steadyNs();
    recent_.push_back(now);
    forget(now);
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

  /// Frames dropped in the last kRecentSeconds.
  uint64_t recent()
  {
    forget(steadyNs());
    return recent_.size();
  }

  /// WARN while frames were dropped recently, OK otherwise; the totals, one value per reason.
  void report(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    const uint64_t n = recent(), all = total();
    if (n > 0)
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "%lu frames dropped in the last %.0f s",
                    static_cast<unsigned long>(n), kRecentSeconds);
    else if (all > 0)
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::OK, "ok (none dropped in the last %.0f s)", kRecentSeconds);
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
    stat.add("dropped in the last 10 s", n);
    for (const auto& d : dropped_)
      stat.add("dropped: " + d.first, d.second);
  }

private:
  void forget(uint64_t now)
  {
    const uint64_t window = static_cast<uint64_t>(kRecentSeconds * 1e9);
    while (!recent_.empty() && (now - recent_.front() > window || recent_.size() > kMaxRecent))
      recent_.pop_front();
  }
  static constexpr size_t kMaxRecent = 100000;  // at most this many counted (10 kHz of drops)

  std::string who_;
  std::map<std::string, uint64_t> dropped_;
  std::deque<uint64_t> recent_;  // steady times of the recent drops
  uint64_t last_warning_ns_ = 0;
};
}  // namespace hfr_egomotion
