// hfr_egomotion/DdsBridgeNodelet: the chain's outputs (egomotion/twist_with_covariance,
// egomotion/odom, /tf; with ~publish_depth the depth stages' depth/image) published on Fast DDS
// under ROS 2's names and types (rt/egomotion/twist_with_covariance, rt/egomotion/odom, rt/tf,
// rt/depth/image), for ROS 2 nodes and other DDS
// readers, with no ros1_bridge. The participant is the package's loopback-only one
// (participant.h) unless the parameters open it.
//
// Threading: the ROS callbacks (the nodelet's single-threaded queue) only convert each message
// into a free slot of a bounded queue per topic (sample_queue.h; a full queue drops the message
// and counts it); one thread per topic writes the queued samples, so a reliable writer's
// blocking write never stalls the chain's callbacks. Nothing is allocated per message once
// running.
#include <atomic>
#include <memory>
#include <thread>

#include <diagnostic_updater/diagnostic_updater.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include "dds_conversions.h"
#include "glue_nodelet.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "hfr_egomotion/dds/sample_queue.h"
#include "hfr_egomotion/ros/parameter_tables.h"
#include "parameters.h"
#include "ros2_geometry_msgsPubSubTypes.h"
#include "ros2_nav_msgsPubSubTypes.h"
#include "ros2_sensor_msgsPubSubTypes.h"
#include "ros2_tf2_msgsPubSubTypes.h"
#include "ros_common.h"

namespace hfr_egomotion
{
namespace
{
DdsTopicQos tfQosDefaults()
{
  DdsTopicQos q;
  q.history_depth = 100;  // ROS 2's tf listeners keep 100
  return q;
}

DdsTopicQos depthQosDefaults()
{
  DdsTopicQos q;
  q.reliable = false;  // ROS 2's sensor-data profile: best effort, keep last 5
  q.history_depth = 5;
  return q;
}

/// One bridged topic: its ROS 1 subscription, queue, DDS writer and publishing thread.
template <class RosMsg, class PubSubType, class Sample>
class BridgedTopic
{
public:
  BridgedTopic(ros::NodeHandle& nh, const std::string& ros_topic, std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> p,
               const std::string& dds_topic, const DdsTopicQos& qos, size_t queue_size)
    : name_(dds_topic), queue_(queue_size), writer_(std::move(p), dds_topic, qos)
  {
    thread_ = std::thread([this] {
      while (queue_.pop([this](Sample& s) {
        if (writer_.write(s))
          ++written_;
        else
          ++failed_;
      }))
      {
      }
    });
    sub_ = nh.subscribe<RosMsg>(ros_topic, 100, [this](const typename RosMsg::ConstPtr& m) {
      queue_.push([&m](Sample& s) { ros2::convert(*m, s); });
    });
  }
  ~BridgedTopic()
  {
    sub_.shutdown();
    queue_.stop();
    if (thread_.joinable())
      thread_.join();
  }

  void report(diagnostic_updater::DiagnosticStatusWrapper& stat, uint64_t& dropped_since) const
  {
    const uint64_t d = queue_.dropped();
    stat.add(name_ + ": received", queue_.pushed() + d);
    stat.add(name_ + ": written", written_.load());
    stat.add(name_ + ": dropped (queue full)", d);
    stat.add(name_ + ": write failed", failed_.load());
    stat.add(name_ + ": matched readers", writer_.matched());
    dropped_since += d + failed_.load();
  }

private:
  std::string name_;
  SampleQueue<Sample> queue_;
  DdsWriter<PubSubType, Sample> writer_;
  std::atomic<uint64_t> written_{ 0 }, failed_{ 0 };
  std::thread thread_;
  ros::Subscriber sub_;
};

DdsTopicQos readTopicQos(const ros::NodeHandle& pnh, const std::vector<ParameterSpec>& table, const std::string& p,
                         DdsTopicQos q)
{
  std::string reliability = q.reliable ? "reliable" : "best_effort", durability = q.transient_local ? "transient_local" : "volatile";
  readChecked(pnh, table, p + "_reliability", reliability);
  readChecked(pnh, table, p + "_history_depth", q.history_depth);
  readChecked(pnh, table, p + "_durability", durability);
  readChecked(pnh, table, p + "_deadline_ms", q.deadline_ms);
  q.reliable = reliability == "reliable";
  q.transient_local = durability == "transient_local";
  return q;
}
}  // namespace

const std::vector<ParameterSpec>& ddsBridgeNodeletParameters()
{
  static const std::vector<ParameterSpec> table = [] {
    std::vector<ParameterSpec> t = ddsParameters();
    for (const char* o : { "twist", "odom", "tf" })
      t.push_back(flagParameter(std::string("publish_") + o, true,
                                std::string("bridge the chain's ") + o + " to DDS"));
    t.push_back(flagParameter("publish_depth", false,
                              "bridge the depth stages' depth/image (32FC1, egomotion.launch depth:=true) to DDS"));
    for (const auto& q : { std::make_pair("twist", DdsTopicQos()), std::make_pair("odom", DdsTopicQos()),
                           std::make_pair("tf", tfQosDefaults()), std::make_pair("depth", depthQosDefaults()) })
      for (ParameterSpec& s : ddsTopicQosParameters(q.first, q.second))
        t.push_back(std::move(s));
    t.push_back(numberParameter("queue_size", ParameterType::Integer, 64, "messages", 1, 100000, false, false,
                                "messages held per topic between the ROS callback and the DDS writer; more are "
                                "dropped and counted"));
    return t;
  }();
  return table;
}

class DdsBridgeRos
{
public:
  DdsBridgeRos(ros::NodeHandle nh, ros::NodeHandle pnh)
    : nh_(nh), pnh_(pnh), diag_(nh, pnh, diagnosticsName(pnh, "dds bridge"))
  {
    const auto& T = ddsBridgeNodeletParameters();
    warnUnknownParameters(pnh_, T, "dds bridge");
    DdsConfig c;
    std::string interfaces = joinList(c.interfaces), peers = joinList(c.initial_peers);
    readChecked(pnh_, T, "domain_id", c.domain_id);
    readChecked(pnh_, T, "interfaces", interfaces);
    readChecked(pnh_, T, "initial_peers", peers);
    readChecked(pnh_, T, "max_initial_peers_range", c.max_initial_peers_range);
    readChecked(pnh_, T, "shared_memory", c.shared_memory);
    readChecked(pnh_, T, "topic_namespace", c.topic_namespace);
    readChecked(pnh_, T, "security_identity_ca", c.security_identity_ca);
    readChecked(pnh_, T, "security_certificate", c.security_certificate);
    readChecked(pnh_, T, "security_private_key", c.security_private_key);
    readChecked(pnh_, T, "security_permissions_ca", c.security_permissions_ca);
    readChecked(pnh_, T, "security_governance", c.security_governance);
    readChecked(pnh_, T, "security_permissions", c.security_permissions);
    c.interfaces = splitList(interfaces);
    c.initial_peers = splitList(peers);
    const std::string bad = c.validate();
    if (!bad.empty())
      throw std::invalid_argument("~" + bad);
    bool twist = true, odom = true, tf = true, depth = false;
    int queue = 64;
    readChecked(pnh_, T, "publish_twist", twist);
    readChecked(pnh_, T, "publish_odom", odom);
    readChecked(pnh_, T, "publish_tf", tf);
    readChecked(pnh_, T, "publish_depth", depth);
    readChecked(pnh_, T, "queue_size", queue);
    const DdsTopicQos twist_qos = readTopicQos(pnh_, T, "twist", DdsTopicQos());
    const DdsTopicQos odom_qos = readTopicQos(pnh_, T, "odom", DdsTopicQos());
    const DdsTopicQos tf_qos = readTopicQos(pnh_, T, "tf", tfQosDefaults());
    const DdsTopicQos depth_qos = readTopicQos(pnh_, T, "depth", depthQosDefaults());
    config_ = c;
    participant_ = createParticipant(c, "hfr_egomotion_dds_bridge");
    const size_t q = static_cast<size_t>(queue);
    if (twist)
      twist_.reset(new Twist(nh_, "egomotion/twist_with_covariance", participant_,
                             c.topic("egomotion/twist_with_covariance"), twist_qos, q));
    if (odom)
      odom_.reset(new Odom(nh_, "egomotion/odom", participant_, c.topic("egomotion/odom"), odom_qos, q));
    if (tf)
      tf_.reset(new Tf(nh_, "/tf", participant_, c.topic("tf"), tf_qos, q));
    if (depth)  // a few slots: a depth image is 256 KB at 256x256
      depth_.reset(new Depth(nh_, "depth/image", participant_, c.topic("depth/image"), depth_qos, 4));
    ROS_INFO_STREAM("hfr_egomotion dds bridge: domain " << c.domain_id << ", interfaces " << joinList(c.interfaces)
                                                        << ", initial peers " << joinList(c.initial_peers)
                                                        << (c.secure() ? ", DDS-Security on" : ""));
    diag_.setHardwareID("none");
    diag_.add("topics", this, &DdsBridgeRos::diagnose);
    diag_timer_ = diagnosticsTimer(nh_, diag_);
  }

private:
  using Twist = BridgedTopic<geometry_msgs::TwistWithCovarianceStamped,
                             geometry_msgs::msg::TwistWithCovarianceStampedPubSubType,
                             geometry_msgs::msg::TwistWithCovarianceStamped>;
  using Odom = BridgedTopic<nav_msgs::Odometry, nav_msgs::msg::OdometryPubSubType, nav_msgs::msg::Odometry>;
  using Tf = BridgedTopic<tf2_msgs::TFMessage, tf2_msgs::msg::TFMessagePubSubType, tf2_msgs::msg::TFMessage>;
  using Depth = BridgedTopic<sensor_msgs::Image, sensor_msgs::msg::ImagePubSubType, sensor_msgs::msg::Image>;

  void diagnose(diagnostic_updater::DiagnosticStatusWrapper& stat)
  {
    uint64_t lost = 0;
    stat.add("domain id", config_.domain_id);
    stat.add("interfaces", joinList(config_.interfaces));
    stat.add("security", config_.secure() ? "on" : "off");
    if (twist_)
      twist_->report(stat, lost);
    if (odom_)
      odom_->report(stat, lost);
    if (tf_)
      tf_->report(stat, lost);
    if (depth_)
      depth_->report(stat, lost);
    // WARN while messages are being lost (since the last report), OK once the link keeps up.
    if (lost > lost_at_last_report_)
      stat.summaryf(diagnostic_msgs::DiagnosticStatus::WARN, "%lu messages not bridged in the last period",
                    static_cast<unsigned long>(lost - lost_at_last_report_));
    else
      stat.summary(diagnostic_msgs::DiagnosticStatus::OK, "ok");
    lost_at_last_report_ = lost;
  }

  ros::NodeHandle nh_, pnh_;
  DdsConfig config_;
  std::shared_ptr<eprosima::fastdds::dds::DomainParticipant> participant_;
  std::unique_ptr<Twist> twist_;
  std::unique_ptr<Odom> odom_;
  std::unique_ptr<Tf> tf_;
  std::unique_ptr<Depth> depth_;
  uint64_t lost_at_last_report_ = 0;
  diagnostic_updater::Updater diag_;
  ros::SteadyTimer diag_timer_;
};

/// The chain's outputs to Fast DDS under ROS 2's names.
class DdsBridgeNodelet : public GlueNodelet<DdsBridgeRos>
{
public:
  DdsBridgeNodelet() : GlueNodelet("DdsBridgeNodelet") {}
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::DdsBridgeNodelet, nodelet::Nodelet)
