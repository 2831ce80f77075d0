// The renderer's rosbag output: topics, encodings, frames (REP 103/105/118) and stamps.
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include "../../src/tools/bag_writer.h"
#include "../test_support.h"

using namespace hfr_egomotion;

TEST(Bag, RenderedFramesBecomeImageCameraInfoDepthAndGroundTruth)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 3, 3);
  c.width = 48;
  c.height = 32;
  const auto frames = test::render(c, true);
  const std::string path = testing::TempDir() + "/render_test.bag";
  {
    BagWriter w(path, c.camera(), c.baseToCamera());
    for (const auto& f : frames)
      w.write(groundTruth(f), f.image, f.depth, f.index > 0 ? 1.0 / c.fps : 0.0);
  }
  rosbag::Bag bag(path, rosbag::bagmode::Read);
  int images = 0, infos = 0, depths = 0, odoms = 0, tfs = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag))
  {
    if (auto img = m.instantiate<sensor_msgs::Image>())
    {
      const ros::Time expect(BagWriter::kStampOffset + frames[static_cast<size_t>(img->header.seq)].stamp);
      EXPECT_EQ(img->header.stamp, expect);
      EXPECT_EQ(img->header.frame_id, "camera_optical_frame");
      if (m.getTopic() == "/camera/image_raw")
      {
        EXPECT_EQ(img->encoding, "mono8");
        EXPECT_EQ(img->step * img->height, img->data.size());
        EXPECT_EQ(img->data[5], frames[static_cast<size_t>(img->header.seq)].image.at<uint8_t>(0, 5));
        ++images;
      }
      else
      {
        EXPECT_EQ(m.getTopic(), "/camera/depth/image");
        EXPECT_EQ(img->encoding, "32FC1");
        ++depths;
      }
    }
    else if (auto info = m.instantiate<sensor_msgs::CameraInfo>())
    {
      EXPECT_DOUBLE_EQ(info->K[0], c.camera().fx);
      EXPECT_DOUBLE_EQ(info->K[2], c.camera().cx);
      EXPECT_EQ(info->width, 48u);
      ++infos;
    }
    else if (auto odom = m.instantiate<nav_msgs::Odometry>())
    {
      EXPECT_EQ(odom->header.frame_id, "odom");
      EXPECT_EQ(odom->child_frame_id, "base_link");
      const size_t k = static_cast<size_t>(odoms);
      EXPECT_NEAR(odom->pose.pose.position.x, frames[k].T_odom_base.translation().x(), 1e-12);
      EXPECT_NEAR(odom->twist.twist.linear.x, k > 0 ? frames[k].motion[0] * c.fps : 0.0, 1e-9);
      EXPECT_NEAR(odom->twist.twist.angular.z, k > 0 ? frames[k].motion[5] * c.fps : 0.0, 1e-9);
      ++odoms;
    }
    else if (auto tf = m.instantiate<tf2_msgs::TFMessage>())
    {
      EXPECT_EQ(m.getTopic(), "/tf_static");
      ASSERT_EQ(tf->transforms.size(), 1u);
      EXPECT_EQ(tf->transforms[0].header.frame_id, "base_link");
      EXPECT_EQ(tf->transforms[0].child_frame_id, "camera_optical_frame");
      EXPECT_NEAR(tf->transforms[0].transform.translation.z, 0.4, 1e-12);
      ++tfs;
    }
  }
  EXPECT_EQ(images, 3);
  EXPECT_EQ(infos, 3);
  EXPECT_EQ(depths, 3);
  EXPECT_EQ(odoms, 3);
  EXPECT_EQ(tfs, 1);
}
