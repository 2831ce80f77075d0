#include <fstream>

#include <gtest/gtest.h>

#include "hfr_egomotion/renderer.h"
#include "hfr_egomotion/sequence_io.h"
#include "test_support.h"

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
  {
    SequenceWriter w(dir, info);
    for (const auto& f : frames)
    {
      SequenceFrame sf;
      sf.index = f.index;
      sf.stamp = f.stamp;
      sf.T_odom_base = f.T_odom_base;
      sf.motion = f.motion;
      w.add(sf, f.image, f.depth);
    }
    w.finish();
  }
  const SequenceReader r(dir);
  ASSERT_EQ(r.size(), 3);
  EXPECT_EQ(r.info().camera.width, 64);
  EXPECT_DOUBLE_EQ(r.info().camera.fx, c.camera().fx);
  EXPECT_LT((r.info().T_base_camera.matrix() - c.baseToCamera().matrix()).norm(), 1e-12);
  EXPECT_EQ(r.info().seed, 9u);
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
}
