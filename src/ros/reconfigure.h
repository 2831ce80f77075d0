// dynamic_reconfigure's protocol (~set_parameters, ~parameter_descriptions, ~parameter_updates:
// rqt_reconfigure and dynparam work with it) for a generated Config, with two differences from
// dynamic_reconfigure::Server: it starts from the values the nodelet has already read and
// checked (Server's init reads the parameter server again, replacing a wrongly typed value by
// the default and clamping one out of range), and a request out of range, or for a parameter
// that cannot change while running, is refused by name against the parameter table, not
// clamped or ignored.
//
// Threading: the service callback runs on the node handle's callback queue; the nodelet gives
// its single-threaded one, so the apply callback needs no lock.
#pragma once

#include <functional>
#include <set>
#include <string>
#include <vector>

#include <dynamic_reconfigure/Config.h>
#include <dynamic_reconfigure/ConfigDescription.h>
#include <dynamic_reconfigure/Reconfigure.h>
#include <ros/ros.h>

#include "hfr_egomotion/runtime/parameters.h"

namespace hfr_egomotion
{
template <typename ConfigType>
class ReconfigureServer
{
public:
  /// `apply` takes an accepted configuration and returns an empty string, or why it refuses it.
  using Apply = std::function<std::string(const ConfigType&)>;

  ReconfigureServer(ros::NodeHandle pnh, const ConfigType& initial, const std::vector<ParameterSpec>& table,
                    Apply apply)
    : pnh_(pnh), table_(table), apply_(std::move(apply)), config_(initial)
  {
    dynamic_reconfigure::Config names;
    ConfigType::__getDefault__().__toMessage__(names);
    for (const auto& d : names.doubles)
      reconfigurable_.insert(d.name);
    for (const auto& i : names.ints)
      reconfigurable_.insert(i.name);
    for (const auto& b : names.bools)
      reconfigurable_.insert(b.name);
    for (const auto& str : names.strs)
      reconfigurable_.insert(str.name);
    descriptions_ = pnh_.advertise<dynamic_reconfigure::ConfigDescription>("parameter_descriptions", 1, true);
    descriptions_.publish(ConfigType::__getDescriptionMessage__());
    updates_ = pnh_.advertise<dynamic_reconfigure::Config>("parameter_updates", 1, true);
    publish();
    service_ = pnh_.advertiseService("set_parameters", &ReconfigureServer::onSet, this);
  }

  const ConfigType& config() const { return config_; }
  /// The number of requests refused so far (diagnostics).
  uint64_t refused() const { return refused_; }

private:
  /// Why the request is refused (a value out of the table's range, or the apply callback's
  /// reason), or "".
  std::string check(const dynamic_reconfigure::Config& req) const
  {
    for (const auto& d : req.doubles)
      if (const std::string bad = checkNumber(d.name, d.value); !bad.empty())
        return bad;
    for (const auto& i : req.ints)
      if (const std::string bad = checkNumber(i.name, i.value); !bad.empty())
        return bad;
    for (const auto& b : req.bools)
      if (const std::string bad = checkReconfigurable(b.name); !bad.empty())
        return bad;
    for (const auto& s : req.strs)
    {
      if (const std::string bad = checkReconfigurable(s.name); !bad.empty())
        return bad;
      const ParameterSpec* p = findParameter(table_, s.name);
      if (!p)
        return "unknown parameter " + s.name;
      if (const std::string bad = p->checkText(s.value); !bad.empty())
        return bad;
    }
    return "";
  }

  std::string checkNumber(const std::string& name, double v) const
  {
    if (const std::string bad = checkReconfigurable(name); !bad.empty())
      return bad;
    const ParameterSpec* p = findParameter(table_, name);
    return p ? p->check(v) : "unknown parameter " + name;
  }

  /// A parameter the Config does not hold cannot change while running (its request would be
  /// ignored silently).
  std::string checkReconfigurable(const std::string& name) const
  {
    return reconfigurable_.count(name) ? "" : name + " cannot be changed while running (restart the nodelet)";
  }

  bool onSet(dynamic_reconfigure::Reconfigure::Request& req, dynamic_reconfigure::Reconfigure::Response& rsp)
  {
    std::string why = check(req.config);
    ConfigType next = config_;
    if (why.empty())
    {
      next.__fromMessage__(req.config);
      dynamic_reconfigure::Config now, then;
      config_.__toMessage__(now);
      next.__toMessage__(then);
      if (now == then)  // nothing changes (a query): the estimator is not rebuilt
      {
        config_.__toMessage__(rsp.config);
        return true;
      }
      why = apply_(next);
    }
    if (why.empty())
    {
      config_ = next;
      publish();
    }
    else
    {
      ++refused_;
      ROS_WARN_STREAM("hfr_egomotion: reconfigure request refused, nothing changed: " << why);
    }
    config_.__toMessage__(rsp.config);  // what is in force
    return true;
  }

  void publish()
  {
    config_.__toServer__(pnh_);
    dynamic_reconfigure::Config msg;
    config_.__toMessage__(msg);
    updates_.publish(msg);
  }

  ros::NodeHandle pnh_;
  std::vector<ParameterSpec> table_;
  Apply apply_;
  ConfigType config_;
  std::set<std::string> reconfigurable_;  ///< the names the Config holds
  ros::Publisher descriptions_, updates_;
  ros::ServiceServer service_;
  uint64_t refused_ = 0;
};
}  // namespace hfr_egomotion
