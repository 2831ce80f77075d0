// dds_play: a bag's camera images and camera_infos published as ROS 2 samples on DDS
// (rt/<camera>/image_raw and rt/<camera>/camera_info, sensor_msgs Image and CameraInfo; its
// /tf_static on rt/tf_static, transient local), at the recorded spacing: for the native front
// end's tests, the demo, and users without a ROS 2
// camera driver at hand. Reads the bag file itself (no ROS master); its participant is the
// package's loopback-only one (participant.h). The bag's /tf_static goes out first, each
// camera_info before its image.
#include <chrono>
#include <cstdio>
#include <iostream>
#include <thread>

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include "../ros/dds_conversions.h"
#include "dds_cli.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "ros2_sensor_msgsPubSubTypes.h"
#include "ros2_tf2_msgsPubSubTypes.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: dds_play BAG [--camera NAME] [--image-topic T] [--info-topic T] [--rate R]
                [--wait-readers N] [--wait S] [DDS options]
Publishes BAG's images (T, default /camera/image_raw) and camera_infos (default
/camera/camera_info) on rt/[NS/]NAME/image_raw and rt/[NS/]NAME/camera_info (NAME default
camera), reliable keep-all, at the recorded spacing divided by R (default 1; 0: as fast as
the readers take them), after N readers (default 1) have matched both topics (at most S s,
default 30).
)";

}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         cli::withDdsOptions({ "camera", "image-topic", "info-topic", "rate", "wait-readers", "wait" }), {});
    if (args.help() || args.positional().size() != 1)
    {
      std::cout << kUsage << cli::kDdsUsage;
      return args.help() ? 0 : 2;
    }
    const DdsConfig c = cli::ddsConfigFromArgs(args);
    const std::string camera = args.str("camera", "camera");
    const std::string image_topic = args.str("image-topic", "/camera/image_raw");
    const std::string info_topic = args.str("info-topic", "/camera/camera_info");
    const double rate = args.num("rate", 1.0);
    auto participant = createParticipant(c, "hfr_egomotion_dds_play");
    DdsTopicQos q;
    q.history_depth = 0;
    DdsWriter<sensor_msgs::msg::ImagePubSubType, sensor_msgs::msg::Image> image_writer(
        participant, c.topic(camera + "/image_raw"), q);
    DdsWriter<sensor_msgs::msg::CameraInfoPubSubType, sensor_msgs::msg::CameraInfo> info_writer(
        participant, c.topic(camera + "/camera_info"), q);
    // The bag's /tf_static (the camera's mount) as ROS 2 publishes it: reliable, transient local.
    DdsTopicQos static_qos;
    static_qos.history_depth = 1;
    static_qos.transient_local = true;
    DdsWriter<tf2_msgs::msg::TFMessagePubSubType, tf2_msgs::msg::TFMessage> static_writer(
        participant, c.topic("tf_static"), static_qos);
    const int readers = args.integer("wait-readers", 1);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(args.num("wait", 30.0));
    while ((image_writer.matched() < readers || info_writer.matched() < readers) &&
           std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (image_writer.matched() < readers || info_writer.matched() < readers)
      throw std::runtime_error("no reader matched " + c.topic(camera + "/image_raw") + " on domain " +
                               std::to_string(c.domain_id));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));

    rosbag::Bag bag(args.positional()[0], rosbag::bagmode::Read);
    // The camera's mount first (transient local: it stays for late readers), then the frames.
    tf2_msgs::msg::TFMessage tf;
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(std::string("/tf_static"))))
      if (auto t = m.instantiate<tf2_msgs::TFMessage>())
      {
        ros2::convert(*t, tf);
        static_writer.write(tf);
        std::this_thread::sleep_for(std::chrono::milliseconds(300));
      }
    rosbag::View view(bag, rosbag::TopicQuery({ image_topic, info_topic }));
    sensor_msgs::msg::Image img;
    sensor_msgs::msg::CameraInfo info;
    int images = 0, infos = 0;
    bool started = false;
    ros::Time first_bag;
    auto first_wall = std::chrono::steady_clock::now();
    for (const rosbag::MessageInstance& m : view)
    {
      if (!started)
      {
        first_bag = m.getTime();
        first_wall = std::chrono::steady_clock::now();
        started = true;
      }
      if (rate > 0.0)
        std::this_thread::sleep_until(first_wall + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                       std::chrono::duration<double>((m.getTime() - first_bag).toSec() / rate)));
      if (auto i = m.instantiate<sensor_msgs::CameraInfo>())
      {
        ros2::convert(*i, info);
        info_writer.write(info);
        ++infos;
      }
      else if (auto im = m.instantiate<sensor_msgs::Image>())
      {
        ros2::convert(*im, img);
        image_writer.write(img);
        ++images;
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(500));  // the reliable writers' last samples
    std::printf("dds_play: %d images, %d camera_infos on %s\n", images, infos, c.topic(camera + "/image_raw").c_str());
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "dds_play: " << e.what() << "\n";
    return 2;
  }
}
