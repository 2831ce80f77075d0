// dds_echo: prints the samples of one of the link's DDS topics (ROS 2 names and types), one
// JSON object a line, for tests and for users checking a link. ROS-free: it needs no ROS 1
// master and no ROS 2. Its participant is the package's loopback-only one (participant.h).
#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <string>
#include <thread>

#include "dds_cli.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "ros2_geometry_msgsPubSubTypes.h"
#include "ros2_nav_msgsPubSubTypes.h"
#include "ros2_sensor_msgsPubSubTypes.h"
#include "ros2_tf2_msgsPubSubTypes.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: dds_echo [--topic twist|odom|tf|depth] [--count N] [--timeout S] [--keep-all]
                [--best-effort] [DDS options]
Prints each sample of rt/[NS/]egomotion/twist_with_covariance (twist, the default),
rt/[NS/]egomotion/odom (odom), rt/[NS/]tf (tf) or rt/[NS/]depth/image (depth: its header,
size, encoding and the FNV-1a hash of its bytes; best effort as the bridge writes it, reliable
with --keep-all)
as one JSON line on stdout; on stderr,
"dds_echo: matched" once a writer has matched, and the count at the end.
  --count N         stop after N samples (exit 0); default: until --timeout
  --timeout S       stop after S seconds (default 60); with --count, exit 1 if fewer came
  --keep-all        reliable keep-all reader (default: reliable, keep last 10)
  --best-effort     best-effort reader
)";

void stamp(std::string& o, const std_msgs::msg::Header& h)
{
  o += "\"sec\":" + std::to_string(h.stamp().sec()) + ",\"nanosec\":" + std::to_string(h.stamp().nanosec()) +
       ",\"frame_id\":\"" + h.frame_id() + "\"";
}

std::string num(double v)
{
  char b[32];
  std::snprintf(b, sizeof(b), "%.17g", v);
  return b;
}

void vec(std::string& o, const char* key, double x, double y, double z)
{
  o += std::string(",\"") + key + "\":[" + num(x) + "," + num(y) + "," + num(z) + "]";
}

template <size_t N>
void array(std::string& o, const char* key, const std::array<double, N>& a)
{
  o += std::string(",\"") + key + "\":[";
  for (size_t i = 0; i < N; ++i)
    o += (i ? "," : "") + num(a[i]);
  o += "]";
}

std::string json(const geometry_msgs::msg::TwistWithCovarianceStamped& m)
{
  std::string o = "{";
  stamp(o, m.header());
  const auto& t = m.twist().twist();
  vec(o, "linear", t.linear().x(), t.linear().y(), t.linear().z());
  vec(o, "angular", t.angular().x(), t.angular().y(), t.angular().z());
  array(o, "covariance", m.twist().covariance());
  return o + "}";
}

std::string json(const nav_msgs::msg::Odometry& m)
{
  std::string o = "{";
  stamp(o, m.header());
  o += ",\"child_frame_id\":\"" + m.child_frame_id() + "\"";
  const auto& p = m.pose().pose();
  vec(o, "position", p.position().x(), p.position().y(), p.position().z());
  o += ",\"orientation\":[" + num(p.orientation().x()) + "," + num(p.orientation().y()) + "," +
       num(p.orientation().z()) + "," + num(p.orientation().w()) + "]";
  const auto& t = m.twist().twist();
  vec(o, "linear", t.linear().x(), t.linear().y(), t.linear().z());
  vec(o, "angular", t.angular().x(), t.angular().y(), t.angular().z());
  return o + "}";
}

std::string json(const tf2_msgs::msg::TFMessage& m)
{
  std::string o = "{\"transforms\":[";
  for (size_t i = 0; i < m.transforms().size(); ++i)
  {
    const auto& t = m.transforms()[i];
    o += i ? ",{" : "{";
    stamp(o, t.header());
    o += ",\"child_frame_id\":\"" + t.child_frame_id() + "\"";
    const auto& tr = t.transform();
    vec(o, "translation", tr.translation().x(), tr.translation().y(), tr.translation().z());
    o += ",\"rotation\":[" + num(tr.rotation().x()) + "," + num(tr.rotation().y()) + "," + num(tr.rotation().z()) +
         "," + num(tr.rotation().w()) + "]}";
  }
  return o + "]}";
}

std::string json(const sensor_msgs::msg::Image& m)
{
  uint64_t h = 1469598103934665603ULL;  // FNV-1a 64 of the pixel bytes
  for (uint8_t b : m.data())
    h = (h ^ b) * 1099511628211ULL;
  std::string o = "{";
  stamp(o, m.header());
  o += ",\"width\":" + std::to_string(m.width()) + ",\"height\":" + std::to_string(m.height()) +
       ",\"encoding\":\"" + m.encoding() + "\",\"step\":" + std::to_string(m.step()) +
       ",\"bytes\":" + std::to_string(m.data().size()) + ",\"fnv1a64\":\"" + std::to_string(h) + "\"";
  return o + "}";
}

template <class PubSubType, class Sample>
int echo(const std::shared_ptr<eprosima::fastdds::dds::DomainParticipant>& p, const std::string& topic,
         const DdsTopicQos& qos, int count, double timeout_s)
{
  std::mutex m;
  std::atomic<int> n{ 0 };
  DdsReader<PubSubType, Sample> reader(p, topic, qos, [&](const Sample& s) {
    const std::string line = json(s);
    std::lock_guard<std::mutex> l(m);
    std::fputs(line.c_str(), stdout);
    std::fputc('\n', stdout);
    std::fflush(stdout);
    ++n;
  });
  bool said_matched = false;
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end && (count <= 0 || n.load() < count))
  {
    if (!said_matched && reader.matched() > 0)
    {
      std::fprintf(stderr, "dds_echo: matched\n");
      said_matched = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  std::fprintf(stderr, "dds_echo: %d samples on %s\n", n.load(), topic.c_str());
  return count > 0 && n.load() < count ? 1 : 0;
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv, cli::withDdsOptions({ "topic", "count", "timeout" }), { "keep-all", "best-effort" });
    if (args.help())
    {
      std::cout << kUsage << cli::kDdsUsage;
      return 0;
    }
    const DdsConfig c = cli::ddsConfigFromArgs(args);
    DdsTopicQos q;
    if (args.has("keep-all"))
      q.history_depth = 0;
    if (args.has("best-effort"))
      q.reliable = false;
    const std::string which = args.str("topic", "twist");
    const int count = args.integer("count", 0);
    const double timeout = args.num("timeout", 60.0);
    auto p = createParticipant(c, "hfr_egomotion_dds_echo");
    if (which == "twist")
      return echo<geometry_msgs::msg::TwistWithCovarianceStampedPubSubType, geometry_msgs::msg::TwistWithCovarianceStamped>(
          p, c.topic("egomotion/twist_with_covariance"), q, count, timeout);
    if (which == "odom")
      return echo<nav_msgs::msg::OdometryPubSubType, nav_msgs::msg::Odometry>(p, c.topic("egomotion/odom"), q, count,
                                                                               timeout);
    if (which == "tf")
    {
      q.history_depth = args.has("keep-all") ? 0 : 100;
      return echo<tf2_msgs::msg::TFMessagePubSubType, tf2_msgs::msg::TFMessage>(p, c.topic("tf"), q, count, timeout);
    }
    if (which == "depth")
    {
      // Best effort, as the bridge writes it by default; --keep-all: reliable keep-all (for a
      // bridge whose depth_reliability is reliable).
      q.reliable = args.has("keep-all");
      q.history_depth = args.has("keep-all") ? 0 : 5;
      return echo<sensor_msgs::msg::ImagePubSubType, sensor_msgs::msg::Image>(p, c.topic("depth/image"), q, count,
                                                                               timeout);
    }
    throw std::invalid_argument("--topic takes twist, odom, tf or depth");
  }
  catch (const std::exception& e)
  {
    std::cerr << "dds_echo: " << e.what() << "\n";
    return 2;
  }
}
