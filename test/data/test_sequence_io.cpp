#include <cstdlib>
#include <fstream>
#include <iterator>

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include "hfr_egomotion/data/renderer.h"
#include "hfr_egomotion/data/sequence_io.h"
#include "../test_support.h"

using namespace hfr_egomotion;

TEST(SequenceIo, FolderRoundTrips)
{
  RenderConfig c = test::smallConfig(TrajectoryType::SixDof, 9, 3);
  c.width = 64;
  c.height = 48;
  const auto frames = test::render(c, true);
  const std::string dir = testing::TempDir() + "/seq_roundtrip";
  SequenceInfo info;
  info.camera = c.camera();
  info.T_base_camera = c.baseToCamera();
  info.fps = c.fps;
  info.scene = "corridor";
  info.trajectory = "6dof";
  info.seed = 9;
  info.has_depth = true;
  info.base_on_ground = true;
  {
    SequenceWriter w(dir, info);
    for (const auto& f : frames)
      w.add(groundTruth(f), f.image, f.depth);
    w.finish();
  }
  const SequenceReader r(dir);
  ASSERT_EQ(r.size(), 3);
  EXPECT_EQ(r.info().camera.width, 64);
  EXPECT_DOUBLE_EQ(r.info().camera.fx, c.camera().fx);
  EXPECT_LT((r.info().T_base_camera.matrix() - c.baseToCamera().matrix()).norm(), 1e-12);
  EXPECT_EQ(r.info().seed, 9u);
  EXPECT_TRUE(r.info().base_on_ground);
  {
    // A folder written before the key existed: unknown, so no ground plane is assumed.
    std::string text;
    {
      std::ifstream in(dir + "/sequence.json");
      text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    const size_t at = text.find("\"base_on_ground\"");
    ASSERT_NE(at, std::string::npos);
    text.erase(at, text.find('\n', at) - at + 1);
    std::ofstream(dir + "/sequence.json") << text;
    EXPECT_FALSE(SequenceReader(dir).info().base_on_ground);
  }
  for (int k = 0; k < 3; ++k)
  {
    const auto& f = r.info().frames[static_cast<size_t>(k)];
    EXPECT_NEAR(f.stamp, frames[static_cast<size_t>(k)].stamp, 1e-15);
    EXPECT_LT((f.T_odom_base.matrix() - frames[static_cast<size_t>(k)].T_odom_base.matrix()).norm(), 1e-12);
    EXPECT_LT((f.motion - frames[static_cast<size_t>(k)].motion).norm(), 1e-15);
    EXPECT_EQ(cv::norm(r.image(k), frames[static_cast<size_t>(k)].image, cv::NORM_INF), 0.0);
    EXPECT_LT(cv::norm(r.depth(k), frames[static_cast<size_t>(k)].depth, cv::NORM_INF), 0.0006);  // mm steps
  }
}

TEST(SequenceIo, MissingOrCorruptFoldersGiveClearErrors)
{
  const std::string none = testing::TempDir() + "/no_such_sequence";
  try
  {
    SequenceReader r(none);
    ADD_FAILURE();
  }
  catch (const SequenceError& e)
  {
    EXPECT_NE(std::string(e.what()).find("not a sequence folder"), std::string::npos) << e.what();
  }
  // A valid description with a corrupt frames.csv.
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 1, 1);
  c.width = c.height = 32;
  const auto frames = test::render(c, false);
  const std::string dir = testing::TempDir() + "/seq_corrupt";
  SequenceInfo info;
  info.camera = c.camera();
  info.fps = 120;
  {
    SequenceWriter w(dir, info);
    SequenceFrame sf;
    w.add(sf, frames[0].image);
  }
  std::ofstream(dir + "/frames.csv", std::ios::app) << "1,0.1,zz,0,0,0,0,0,1,0,0,0,0,0,0\n";
  try
  {
    SequenceReader r(dir);
    ADD_FAILURE();
  }
  catch (const SequenceError& e)
  {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
  // A frame index beyond int's range (it was converted to int: undefined) or a fraction.
  for (const char* index : { "1e12", "0.5", "nan" })
  {
    {
      SequenceWriter w(dir, info);
      SequenceFrame sf;
      w.add(sf, frames[0].image);
    }
    std::ofstream(dir + "/frames.csv", std::ios::app) << index << ",0.1,0,0,0,0,0,0,1,0,0,0,0,0,0\n";
    try
    {
      SequenceReader r(dir);
      ADD_FAILURE() << index;
    }
    catch (const SequenceError& e)
    {
      EXPECT_NE(std::string(e.what()).find("line 3: the frame index is not a whole number"), std::string::npos)
          << e.what();
    }
  }
}

TEST(SequenceIo, SevenScenesFolderIsReadWithItsConventions)
{
  // Three frames in the 7-Scenes layout: JPEG colour, 16-bit mm depth, camera-to-world poses.
  const std::string dir = testing::TempDir() + "/seven_scenes";
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  std::ofstream(dir + "/camera-intrinsics.txt") << "585 0 320\n0 585 240\n0 0 1\n";
  std::vector<Eigen::Isometry3d> T_world_camera;
  for (int k = 0; k < 3; ++k)
  {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = Eigen::AngleAxisd(0.01 * k, Eigen::Vector3d(0.2, 1.0, 0.1).normalized()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.005 * k, -0.002 * k, 0.01 * k);
    T_world_camera.push_back(T);
    char name[64];
    std::snprintf(name, sizeof(name), "/frame-%06d.", k);
    std::ofstream pose(dir + name + "pose.txt");
    pose.precision(17);
    pose << T.matrix() << "\n";
    cv::Mat colour(480, 640, CV_8UC3, cv::Scalar(20 * k, 100, 200));
    ASSERT_TRUE(cv::imwrite(dir + name + "color.jpg", colour));
    ASSERT_TRUE(cv::imwrite(dir + name + "depth.png", cv::Mat(480, 640, CV_16U, cv::Scalar(1500))));
  }
  const std::unique_ptr<FrameSource> s = openSequence(dir, "7scenes", 30.0);
  ASSERT_EQ(s->size(), 3);
  EXPECT_EQ(s->info().camera.width, 640);
  EXPECT_DOUBLE_EQ(s->info().camera.fx, 585.0);
  EXPECT_DOUBLE_EQ(s->info().frames[2].stamp, 2.0 / 30.0);
  EXPECT_TRUE(s->info().has_depth);
  EXPECT_NEAR(s->depth(1).at<float>(10, 10), 1.5f, 1e-6);
  EXPECT_EQ(s->image(0).type(), CV_8UC1);
  for (int k = 0; k < 3; ++k)
  {
    const auto& f = s->info().frames[static_cast<size_t>(k)];
    // base_link is the camera's body frame: T_odom_base · T_base_camera is the file's pose.
    EXPECT_LT(((f.T_odom_base * s->info().T_base_camera).matrix() - T_world_camera[k].matrix()).norm(), 1e-9);
    if (k > 0)
    {
      const Vector6d m = relativeMotion(s->info().frames[static_cast<size_t>(k - 1)].T_odom_base, f.T_odom_base);
      EXPECT_LT((f.motion - m).norm(), 1e-12);
      // Camera forward (optical z) is base_link x: a camera moving along +z moves base_link along +x.
      EXPECT_GT(f.motion[0], 0.0);
    }
  }
  EXPECT_THROW(openSequence(dir, "nonsense", 10.0), SequenceError);
}
