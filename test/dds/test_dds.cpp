// The Fast DDS link without ROS: the CDR bytes of the generated ROS 2 types decoded field by
// field by a hand-written decoder (the layout a ROS 2 node reads; no fastddsgen code in the
// decoder), the loopback-only participant (a sample goes through, and no socket of this process
// is bound to anything but 127.0.0.1), and the refusals of a bad or unsafe configuration.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/attributes/ParticipantAttributes.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "hfr_egomotion/dds/endpoints.h"
#include "hfr_egomotion/dds/frontend_config.h"
#include "hfr_egomotion/dds/participant.h"
#include "hfr_egomotion/dds/sample_queue.h"
#include "ros2_geometry_msgsPubSubTypes.h"
#include "ros2_nav_msgsPubSubTypes.h"
#include "ros2_sensor_msgsPubSubTypes.h"
#include "dds_test_support.h"

namespace hfr_egomotion
{
namespace
{
/// Reads CDR (little-endian, XCDR1 alignment: each primitive aligned to its size, counted
/// from the end of the 4-byte encapsulation header), as a ROS 2 node's type support does.
class CdrReader
{
public:
  CdrReader(const uint8_t* data, size_t size) : d_(data), n_(size)
  {
    EXPECT_GE(n_, 4u);
    EXPECT_EQ(d_[0], 0x00);  // CDR_LE: 0x0001
    EXPECT_EQ(d_[1], 0x01);
    pos_ = 4;
  }
  template <class T>
  T get()
  {
    const size_t a = sizeof(T);
    pos_ = 4 + ((pos_ - 4 + a - 1) / a) * a;
    T v{};
    if (pos_ + a > n_)
    {
      ADD_FAILURE() << "read past the end at " << pos_;
      return v;
    }
    std::memcpy(&v, d_ + pos_, a);  // the test runs on a little-endian host
    pos_ += a;
    return v;
  }
  std::string string()
  {
    const uint32_t len = get<uint32_t>();  // including the terminating NUL
    if (len == 0 || pos_ + len > n_)
    {
      ADD_FAILURE() << "bad string length " << len;
      return "";
    }
    std::string s(reinterpret_cast<const char*>(d_ + pos_), len - 1);
    EXPECT_EQ(d_[pos_ + len - 1], 0);
    pos_ += len;
    return s;
  }
  size_t offset() const { return pos_; }

private:
  const uint8_t* d_;
  size_t n_, pos_ = 0;
};

template <class PubSubType, class Sample>
std::vector<uint8_t> serialize(Sample& s)
{
  PubSubType t;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(t.getSerializedSizeProvider(&s)());
  EXPECT_TRUE(t.serialize(&s, &payload));
  return std::vector<uint8_t>(payload.data, payload.data + payload.length);
}

TEST(Ros2Cdr, TwistWithCovarianceStampedFieldByField)
{
  geometry_msgs::msg::TwistWithCovarianceStamped m;
  m.header().stamp().sec(1700000000);
  m.header().stamp().nanosec(123456789u);
  m.header().frame_id("base_link");  // 9 chars + NUL: the doubles after it need padding
  m.twist().twist().linear().x(0.5);
  m.twist().twist().linear().y(-0.25);
  m.twist().twist().linear().z(0.125);
  m.twist().twist().angular().x(0.01);
  m.twist().twist().angular().y(-0.02);
  m.twist().twist().angular().z(0.3);
  for (int i = 0; i < 36; ++i)
    m.twist().covariance()[static_cast<size_t>(i)] = 0.001 * i - 0.01;
  using T = geometry_msgs::msg::TwistWithCovarianceStampedPubSubType;
  EXPECT_EQ(T().getName(), std::string("geometry_msgs::msg::dds_::TwistWithCovarianceStamped_"));
  const std::vector<uint8_t> b = serialize<T>(m);
  CdrReader r(b.data(), b.size());
  EXPECT_EQ(r.get<int32_t>(), 1700000000);
  EXPECT_EQ(r.get<uint32_t>(), 123456789u);
  EXPECT_EQ(r.string(), "base_link");
  EXPECT_EQ(r.offset(), 4u + 8 + 4 + 10);
  const double lin[] = { 0.5, -0.25, 0.125 }, ang[] = { 0.01, -0.02, 0.3 };
  for (double v : lin)
    EXPECT_EQ(r.get<double>(), v);
  EXPECT_EQ(r.offset(), 4u + 24 + 24);  // the first double at 24 (22 rounded up to 8)
  for (double v : ang)
    EXPECT_EQ(r.get<double>(), v);
  for (int i = 0; i < 36; ++i)
    EXPECT_EQ(r.get<double>(), 0.001 * i - 0.01) << i;
  EXPECT_EQ(r.offset(), 4u + 24 + 6 * 8 + 36 * 8);
  EXPECT_EQ(b.size(), r.offset());
}

TEST(Ros2Cdr, OdometryFieldByField)
{
  nav_msgs::msg::Odometry m;
  m.header().stamp().sec(-3);  // int32: a negative second survives
  m.header().stamp().nanosec(999999999u);
  m.header().frame_id("odom");
  m.child_frame_id("base_link");
  m.pose().pose().position().x(1.0);
  m.pose().pose().position().y(2.0);
  m.pose().pose().position().z(3.0);
  m.pose().pose().orientation().x(0.0);
  m.pose().pose().orientation().y(0.0);
  m.pose().pose().orientation().z(0.6);
  m.pose().pose().orientation().w(0.8);
  m.pose().covariance()[7] = 4.0;
  m.twist().twist().linear().x(0.7);
  m.twist().covariance()[35] = 9.0;
  using T = nav_msgs::msg::OdometryPubSubType;
  EXPECT_EQ(T().getName(), std::string("nav_msgs::msg::dds_::Odometry_"));
  const std::vector<uint8_t> b = serialize<T>(m);
  CdrReader r(b.data(), b.size());
  EXPECT_EQ(r.get<int32_t>(), -3);
  EXPECT_EQ(r.get<uint32_t>(), 999999999u);
  EXPECT_EQ(r.string(), "odom");
  EXPECT_EQ(r.string(), "base_link");
  const double pose[] = { 1, 2, 3, 0, 0, 0.6, 0.8 };
  for (double v : pose)
    EXPECT_EQ(r.get<double>(), v);
  for (int i = 0; i < 36; ++i)
    EXPECT_EQ(r.get<double>(), i == 7 ? 4.0 : 0.0);
  EXPECT_EQ(r.get<double>(), 0.7);
  for (int i = 0; i < 5; ++i)
    EXPECT_EQ(r.get<double>(), 0.0);
  for (int i = 0; i < 36; ++i)
    EXPECT_EQ(r.get<double>(), i == 35 ? 9.0 : 0.0);
  EXPECT_EQ(b.size(), r.offset());
}

TEST(Ros2Cdr, ImageFieldByField)
{
  sensor_msgs::msg::Image m;
  m.header().stamp().sec(5);
  m.header().frame_id("camera");
  m.height(2);
  m.width(3);
  m.encoding("mono8");
  m.is_bigendian(1);
  m.step(3);
  m.data({ 1, 2, 3, 4, 5, 6 });
  using T = sensor_msgs::msg::ImagePubSubType;
  EXPECT_EQ(T().getName(), std::string("sensor_msgs::msg::dds_::Image_"));
  const std::vector<uint8_t> b = serialize<T>(m);
  CdrReader r(b.data(), b.size());
  EXPECT_EQ(r.get<int32_t>(), 5);
  EXPECT_EQ(r.get<uint32_t>(), 0u);
  EXPECT_EQ(r.string(), "camera");
  EXPECT_EQ(r.get<uint32_t>(), 2u);
  EXPECT_EQ(r.get<uint32_t>(), 3u);
  EXPECT_EQ(r.string(), "mono8");
  EXPECT_EQ(r.get<uint8_t>(), 1);
  EXPECT_EQ(r.get<uint32_t>(), 3u);  // aligned to 4 after the byte
  EXPECT_EQ(r.get<uint32_t>(), 6u);  // the sequence's length
  for (uint8_t v = 1; v <= 6; ++v)
    EXPECT_EQ(r.get<uint8_t>(), v);
  EXPECT_EQ(b.size(), r.offset());
}

TEST(DdsConfig, RefusesWhatIsNotSafeOrNotValid)
{
  DdsConfig c;
  EXPECT_TRUE(c.validate().empty());
  EXPECT_EQ(c.interfaces, std::vector<std::string>{ "127.0.0.1" });
  EXPECT_EQ(c.topic("egomotion/odom"), "rt/egomotion/odom");
  c.topic_namespace = "robot1";
  EXPECT_EQ(c.topic("egomotion/odom"), "rt/robot1/egomotion/odom");
  DdsConfig bad = c;
  bad.interfaces = { "lo" };  // a name, not an address
  EXPECT_NE(bad.validate().find("interfaces"), std::string::npos);
  bad = c;
  bad.domain_id = 233;
  EXPECT_NE(bad.validate().find("domain_id"), std::string::npos);
  bad = c;
  bad.security_governance = "/tmp/governance.p7s";  // one file of six
  EXPECT_NE(bad.validate().find("six"), std::string::npos);
  EXPECT_THROW(participantQos(bad, "x"), std::invalid_argument);
  EXPECT_EQ(splitList(" 127.0.0.1, 10.0.0.2 ,,"), (std::vector<std::string>{ "127.0.0.1", "10.0.0.2" }));
}

TEST(DdsParticipant, QosIsLoopbackOnlyAndNeverTheDefaults)
{
  DdsConfig c;
  const auto q = participantQos(c, "test");
  EXPECT_FALSE(q.transport().use_builtin_transports);
  ASSERT_EQ(q.transport().user_transports.size(), 1u);
  const auto& b = q.wire_protocol().builtin;
  EXPECT_TRUE(b.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(q.wire_protocol().default_multicast_locator_list.empty());
  ASSERT_EQ(b.metatrafficUnicastLocatorList.size(), 1u);
  ASSERT_EQ(b.initialPeersList.size(), 1u);
  EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::ip_to_string(*b.initialPeersList.begin()), "127.0.0.1");
  EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::ip_to_string(*b.metatrafficUnicastLocatorList.begin()), "127.0.0.1");
}

TEST(DdsParticipant, RefusesToStartWithADiscoveryServer)
{
  setenv("ROS_DISCOVERY_SERVER", "10.1.2.3:11811", 1);
  EXPECT_THROW(createParticipant(DdsConfig(), "test"), std::runtime_error);
  unsetenv("ROS_DISCOVERY_SERVER");
}

// Two participants of this process on a random domain, Fast DDS's intraprocess shortcut off so
// that the samples go through the UDP transport: every sample written reaches the reader, and
// every socket the process holds is bound to 127.0.0.1.
TEST(DdsParticipant, LoopbackSamplesArriveAndNoSocketLeavesTheHost)
{
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  DdsConfig c;
  c.domain_id = test::randomDomainId();
  auto pub = createParticipant(c, "test_pub");
  auto sub = createParticipant(c, "test_sub");
  DdsTopicQos qos;
  qos.history_depth = 0;  // keep all: reliable, nothing lost
  std::mutex m;
  std::condition_variable cv;
  std::vector<double> got;
  using TwistT = geometry_msgs::msg::TwistWithCovarianceStamped;
  DdsReader<geometry_msgs::msg::TwistWithCovarianceStampedPubSubType, TwistT> reader(
      sub, c.topic("egomotion/twist_with_covariance"), qos, [&](const TwistT& s) {
        std::lock_guard<std::mutex> l(m);
        got.push_back(s.twist().twist().linear().x());
        cv.notify_all();
      });
  DdsWriter<geometry_msgs::msg::TwistWithCovarianceStampedPubSubType, TwistT> writer(
      pub, c.topic("egomotion/twist_with_covariance"), qos);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while ((writer.matched() < 1 || reader.matched() < 1) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_GE(writer.matched(), 1) << "no match on domain " << c.domain_id;
  for (int i = 0; i < 50; ++i)
  {
    TwistT s;
    s.twist().twist().linear().x(0.01 * i);
    ASSERT_TRUE(writer.write(s));
  }
  {
    std::unique_lock<std::mutex> l(m);
    cv.wait_until(l, deadline, [&] { return got.size() >= 50; });
    ASSERT_EQ(got.size(), 50u);
    for (int i = 0; i < 50; ++i)
      EXPECT_EQ(got[static_cast<size_t>(i)], 0.01 * i);
  }
  const test::SocketReport sockets = test::socketsOf(getpid());
  std::printf("[ sockets  ] %d bound to 127.0.0.1, %d elsewhere\n", sockets.loopback, sockets.other);
  EXPECT_GT(sockets.loopback, 0);
  EXPECT_EQ(sockets.other, 0) << sockets.others;
}
// config/fastdds_loopback.xml, the profile for a ROS 2 node or a tool on the other side of the
// link, reads as the same loopback-only participant.
TEST(DdsParticipant, ShippedLoopbackProfileIsLoopbackOnly)
{
  namespace x = eprosima::fastrtps::xmlparser;
  ASSERT_EQ(x::XMLProfileManager::loadXMLFile(HFR_CONFIG_DIR "/fastdds_loopback.xml"), x::XMLP_ret::XML_OK);
  eprosima::fastrtps::ParticipantAttributes a;
  ASSERT_EQ(x::XMLProfileManager::fillParticipantAttributes("hfr_loopback", a), x::XMLP_ret::XML_OK);
  EXPECT_FALSE(a.rtps.useBuiltinTransports);
  ASSERT_EQ(a.rtps.userTransports.size(), 1u);
  const auto* udp = dynamic_cast<const eprosima::fastdds::rtps::UDPv4TransportDescriptor*>(a.rtps.userTransports[0].get());
  ASSERT_NE(udp, nullptr);
  EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{ "127.0.0.1" });
  EXPECT_GE(udp->maxInitialPeersRange, 16u);
  const auto& b = a.rtps.builtin;
  EXPECT_TRUE(b.metatrafficMulticastLocatorList.empty());
  EXPECT_TRUE(a.rtps.defaultMulticastLocatorList.empty());
  auto onlyLoopback = [](const auto& list) {
    ASSERT_EQ(list.size(), 1u);
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::ip_to_string(*list.begin()), "127.0.0.1");
  };
  onlyLoopback(b.metatrafficUnicastLocatorList);
  onlyLoopback(b.initialPeersList);
  onlyLoopback(a.rtps.defaultUnicastLocatorList);
}

// The bridge's queue: bounded, oldest first, a full queue drops (and counts) the new message,
// and stop() ends a waiting consumer.
TEST(SampleQueue, BoundedOldestFirstDropsWhenFull)
{
  SampleQueue<std::string> q(4);
  for (int i = 0; i < 6; ++i)
    q.push([i](std::string& s) { s.assign(std::to_string(i)); });
  EXPECT_EQ(q.size(), 4u);
  EXPECT_EQ(q.dropped(), 2u);
  EXPECT_EQ(q.pushed(), 4u);
  std::vector<std::string> got;
  std::thread consumer([&] {
    while (q.pop([&](std::string& s) { got.push_back(s); }))
    {
    }
  });
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (q.size() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  q.push([](std::string& s) { s.assign("6"); });
  while (q.size() > 0 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  q.stop();
  consumer.join();
  EXPECT_EQ(got, (std::vector<std::string>{ "0", "1", "2", "3", "6" }));
}

/// A fresh example set of DDS-Security files (scripts/dds_security_example) in a new folder.
std::string securityFiles(const char* cn)
{
  char dir[] = "/tmp/hfr_dds_security_XXXXXX";
  if (!mkdtemp(dir))
    return "";
  const std::string cmd = std::string("bash " HFR_SOURCE_DIR "/scripts/dds_security_example ") + dir + " " + cn +
                          " > /dev/null 2>&1";
  return std::system(cmd.c_str()) == 0 ? std::string(dir) : std::string();
}

// With DDS-Security on (the example files, encrypted discovery and data), a reader with the same
// CA's credentials receives every sample; a reader without credentials, and one whose
// credentials come from another CA, receive nothing and never match.
TEST(DdsSecurity, OnlyAnAuthenticatedReaderReceives)
{
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  const std::string ours = securityFiles("hfr_egomotion"), theirs = securityFiles("hfr_egomotion");
  ASSERT_FALSE(ours.empty());
  ASSERT_FALSE(theirs.empty());
  DdsConfig secure;
  secure.domain_id = test::randomDomainId();
  secure.useSecurityDirectory(ours);
  DdsConfig plain = secure, other = secure;
  plain.security_identity_ca = plain.security_certificate = plain.security_private_key = "";
  plain.security_permissions_ca = plain.security_governance = plain.security_permissions = "";
  other.useSecurityDirectory(theirs);
  ASSERT_TRUE(plain.validate().empty());
  auto pub = createParticipant(secure, "secure_writer");
  auto sub_ok = createParticipant(secure, "secure_reader");
  auto sub_plain = createParticipant(plain, "plain_reader");
  auto sub_other = createParticipant(other, "other_ca_reader");
  DdsTopicQos qos;
  qos.history_depth = 0;
  using TwistT = geometry_msgs::msg::TwistWithCovarianceStamped;
  using TwistPS = geometry_msgs::msg::TwistWithCovarianceStampedPubSubType;
  std::atomic<int> ok{ 0 }, leaked{ 0 };
  const std::string topic = secure.topic("egomotion/twist_with_covariance");
  DdsReader<TwistPS, TwistT> r_ok(sub_ok, topic, qos, [&](const TwistT&) { ++ok; });
  DdsReader<TwistPS, TwistT> r_plain(sub_plain, topic, qos, [&](const TwistT&) { ++leaked; });
  DdsReader<TwistPS, TwistT> r_other(sub_other, topic, qos, [&](const TwistT&) { ++leaked; });
  DdsWriter<TwistPS, TwistT> writer(pub, topic, qos);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (r_ok.matched() < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(r_ok.matched(), 1) << "the authenticated reader did not match within 20 s";
  std::this_thread::sleep_for(std::chrono::seconds(2));  // time for the others to (fail to) match
  for (int i = 0; i < 20; ++i)
  {
    TwistT s;
    s.twist().twist().linear().x(i);
    ASSERT_TRUE(writer.write(s));
  }
  while (ok.load() < 20 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  EXPECT_EQ(ok.load(), 20);
  EXPECT_EQ(leaked.load(), 0);
  EXPECT_EQ(r_plain.matched(), 0);
  EXPECT_EQ(r_other.matched(), 0);
  EXPECT_EQ(writer.matched(), 1);
  std::system(("rm -rf " + ours + " " + theirs).c_str());
}

/// `text` written to a fresh file; its path.
std::string writeFile(const std::string& text)
{
  char path[] = "/tmp/hfr_frontend_XXXXXX";
  const int fd = mkstemp(path);
  EXPECT_GE(fd, 0);
  EXPECT_EQ(write(fd, text.data(), text.size()), static_cast<ssize_t>(text.size()));
  close(fd);
  return path;
}

// The front end's parameter file: the shipped one reads; camera_mount, the analytic basis's keys,
// the time rules and the estimator's keys are set by name; unknown keys, wrong types and values out
// of range are refused by name.
TEST(FrontendConfig, ReadsByNameAndRefusesBadValues)
{
  const FrontendConfig shipped = loadFrontendConfig(HFR_CONFIG_DIR "/egomotion_dds.yaml");
  EXPECT_TRUE(shipped.basis_file.empty());
  EXPECT_EQ(shipped.analytic.dofs, "pioneer");
  EXPECT_FALSE(shipped.have_mount);
  const std::string good = writeFile("%YAML:1.0\ncamera_mount: [0.2, 0.0, 0.5, 10]\ngrid_cols: 17\n"
                                     "merge_factor: 0.3\nsigma_intensity: 0.01\nloss: \"cauchy\"\ncamera: \"cam\"\n");
  const FrontendConfig c = loadFrontendConfig(good);
  EXPECT_TRUE(c.have_mount);
  EXPECT_EQ(c.camera_mount[3], 10.0);
  EXPECT_EQ(c.analytic.grid_cols, 17);
  EXPECT_EQ(c.pipeline.merge_factor, 0.3);
  EXPECT_EQ(c.estimator.sigma_intensity, 0.01);
  EXPECT_EQ(c.camera, "cam");
  for (const std::pair<const char*, const char*>& bad :
       { std::make_pair("no_such_key: 1\n", "no_such_key"), std::make_pair("grid_cols: 1\n", "grid_cols"),
         std::make_pair("assumed_depth: \"2\"\n", "assumed_depth"), std::make_pair("camera_mount: [1, 2]\n", "camera_mount"),
         std::make_pair("dofs: \"vq\"\n", "vq"), std::make_pair("sigma_intensity: -1\n", "sigma_intensity"),
         std::make_pair("translation_model: \"ground_plane\"\nmax_range: 12\nfar_depth: 8\n", "far_depth") })
  {
    const std::string path = writeFile(std::string("%YAML:1.0\n") + bad.first);
    try
    {
      loadFrontendConfig(path);
      ADD_FAILURE() << bad.first << " was accepted";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(bad.second), std::string::npos) << e.what();
    }
    unlink(path.c_str());
  }
  unlink(good.c_str());
}

// The socket check can fail: a socket bound to 0.0.0.0 (nothing is sent) is reported.
TEST(DdsTestSupport, SocketCheckSeesAWildcardBind)
{
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_ANY);
  ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  const test::SocketReport r = test::socketsOf(getpid());
  close(fd);
  EXPECT_GE(r.other, 1);
  EXPECT_NE(r.others.find("udp 00000000:"), std::string::npos) << r.others;
}
}  // namespace
}  // namespace hfr_egomotion
