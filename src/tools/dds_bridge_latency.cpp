// dds_bridge_latency: the DDS bridge's latency, ROS 1 publish to DDS receive, at a camera rate.
// In one process: DdsBridgeNodelet loaded through nodelet::Loader (as in a manager), a ROS 1
// publisher of egomotion/twist_with_covariance (the chain's topic, intraprocess as from the
// egomotion nodelet), and a Fast DDS reader of rt/egomotion/twist_with_covariance with Fast
// DDS's intraprocess shortcut off, so each sample goes through the UDP loopback transport as to a
// reader in another process. Needs a ROS master (scripts/benchmark starts a private one).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <thread>

#include <geometry_msgs/TwistWithCovarianceStamped.h>
#include <nodelet/loader.h>
#include <ros/ros.h>

#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "cli.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "ros2_geometry_msgsPubSubTypes.h"

using namespace hfr_egomotion;
using Clock = std::chrono::steady_clock;

int main(int argc, char** argv)
{
  ros::init(argc, argv, "dds_bridge_latency", ros::init_options::AnonymousName | ros::init_options::NoSigintHandler);
  try
  {
    const cli::Args args(argc, argv, { "rate", "count", "domain", "json" }, {});
    if (args.help())
    {
      std::printf("usage: dds_bridge_latency [--rate HZ (120)] [--count N (1200)] [--domain D (random)] [--json FILE]\n");
      return 0;
    }
    const double rate = args.num("rate", 120.0);
    const int count = args.integer("count", 1200);
    std::mt19937 g(static_cast<unsigned>(Clock::now().time_since_epoch().count()));
    const int domain = args.integer("domain", 100 + static_cast<int>(g() % 100));
    eprosima::fastrtps::LibrarySettingsAttributes library;
    library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
    eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);

    ros::NodeHandle nh;
    const std::string bridge = ros::this_node::getName() + "_bridge";
    nh.setParam(bridge + "/domain_id", domain);
    nh.setParam(bridge + "/twist_history_depth", 0);  // keep all: every sample counts
    nh.setParam(bridge + "/publish_odom", false);
    nh.setParam(bridge + "/publish_tf", false);
    nodelet::Loader loader(false);
    nodelet::M_string remap;
    nodelet::V_string nargv;
    if (!loader.load(bridge, "hfr_egomotion/DdsBridgeNodelet", remap, nargv))
      throw std::runtime_error("could not load hfr_egomotion/DdsBridgeNodelet");
    ros::Publisher pub = nh.advertise<geometry_msgs::TwistWithCovarianceStamped>("egomotion/twist_with_covariance", 100);

    DdsConfig c;
    c.domain_id = domain;
    auto participant = createParticipant(c, "hfr_egomotion_latency_reader");
    DdsTopicQos q;
    q.history_depth = 0;
    std::mutex m;
    std::map<std::pair<int32_t, uint32_t>, Clock::time_point> sent;
    std::vector<double> latency_ms;
    using Twist = geometry_msgs::msg::TwistWithCovarianceStamped;
    DdsReader<geometry_msgs::msg::TwistWithCovarianceStampedPubSubType, Twist> reader(
        participant, c.topic("egomotion/twist_with_covariance"), q, [&](const Twist& s) {
          const auto now = Clock::now();
          std::lock_guard<std::mutex> l(m);
          const auto it = sent.find({ s.header().stamp().sec(), s.header().stamp().nanosec() });
          if (it != sent.end())
            latency_ms.push_back(std::chrono::duration<double, std::milli>(now - it->second).count());
        });
    const auto deadline = Clock::now() + std::chrono::seconds(30);
    while ((reader.matched() < 1 || pub.getNumSubscribers() < 1) && Clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (reader.matched() < 1 || pub.getNumSubscribers() < 1)
      throw std::runtime_error("the bridge did not connect within 30 s");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const auto period = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / rate));
    auto next = Clock::now();
    for (int i = 0; i < count; ++i)
    {
      std::this_thread::sleep_until(next);
      next += period;
      geometry_msgs::TwistWithCovarianceStamped::Ptr t(new geometry_msgs::TwistWithCovarianceStamped);
      t->header.stamp = ros::Time(1000.0 + i / rate);
      t->header.frame_id = "base_link";
      t->twist.twist.linear.x = 0.001 * i;
      {
        std::lock_guard<std::mutex> l(m);
        sent[{ static_cast<int32_t>(t->header.stamp.sec), t->header.stamp.nsec }] = Clock::now();
      }
      pub.publish(t);
    }
    std::this_thread::sleep_for(std::chrono::seconds(1));
    std::vector<double> v;
    {
      std::lock_guard<std::mutex> l(m);
      v = latency_ms;
    }
    if (v.empty())
      throw std::runtime_error("no sample arrived");
    std::sort(v.begin(), v.end());
    const double median = v[v.size() / 2], p99 = v[std::min(v.size() - 1, v.size() * 99 / 100)], max = v.back();
    std::printf("dds bridge latency at %.0f Hz (ROS 1 publish to DDS receive over UDP 127.0.0.1): %zu of %d samples, "
                "median %.3f ms, p99 %.3f ms, max %.3f ms\n",
                rate, v.size(), count, median, p99, max);
    if (args.has("json"))
    {
      std::ofstream f(args.str("json"));
      f << "{\"dds_bridge_latency_ms_median\": " << median << ", \"dds_bridge_latency_ms_p99\": " << p99
        << ", \"dds_bridge_latency_ms_max\": " << max << ", \"dds_bridge_samples_sent\": " << count
        << ", \"dds_bridge_samples_received\": " << v.size() << ", \"dds_bridge_rate_hz\": " << rate << "}\n";
    }
    loader.clear();
    return v.size() == static_cast<size_t>(count) ? 0 : 1;
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "dds_bridge_latency: %s\n", e.what());
    return 2;
  }
}
