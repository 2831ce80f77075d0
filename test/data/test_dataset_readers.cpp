// Readers of public datasets: each test writes a small folder in the dataset's layout with
// known poses under testing::TempDir() and checks the conventions of sequence_io.h.
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <gtest/gtest.h>

#include "hfr_egomotion/data/sequence_io.h"

using namespace hfr_egomotion;

namespace
{
std::string freshDir(const std::string& name)
{
  const std::string dir = testing::TempDir() + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

double poseError(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b)
{
  return (a.matrix() - b.matrix()).norm();
}

// A pose moving at constant velocity: translation linear in t, rotation at a constant rate about
// a fixed axis (so linear interpolation and slerp between samples are exact).
struct ConstantVelocity
{
  Eigen::Isometry3d T0;
  Eigen::Vector3d v_world;
  Eigen::Vector3d w_body;  // rad/s in the moving frame

  Eigen::Isometry3d at(double tau) const
  {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = T0.linear() * expSO3(w_body * tau);
    T.translation() = T0.translation() + v_world * tau;
    return T;
  }
};

Eigen::Isometry3d rotationAndTranslation(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t)
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

void writeTumPose(std::ostream& out, const std::string& stamp, const Eigen::Isometry3d& T)
{
  const Eigen::Quaterniond q(T.linear());
  const Eigen::Vector3d p = T.translation();
  out << stamp << ' ' << p.x() << ' ' << p.y() << ' ' << p.z() << ' ' << q.x() << ' ' << q.y() << ' ' << q.z() << ' '
      << q.w() << "\n";
}

std::string fixed6(double t)
{
  char s[64];
  std::snprintf(s, sizeof(s), "%.6f", t);
  return s;
}

// Runs `make` and expects a SequenceError whose message holds every one of `parts`.
void expectError(const std::function<void()>& make, const std::vector<std::string>& parts)
{
  try
  {
    make();
    ADD_FAILURE() << "no SequenceError";
  }
  catch (const SequenceError& e)
  {
    for (const auto& p : parts)
      EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << "'" << p << "' not in: " << e.what();
  }
}

// ---------------------------------------------------------------------------------------------
// TUM RGB-D: 7 images at 30 Hz, ground truth at 100 Hz at other stamps, with a gap.

struct TumFolder
{
  std::string dir;
  ConstantVelocity camera;          // optical-frame pose in the world, tau = t - t0
  double t0 = 1305031102.0;
  std::vector<double> kept_stamps;  // the images that have ground truth
};

TumFolder writeTumFolder(const std::string& name)
{
  TumFolder f;
  f.dir = freshDir(name);
  f.camera.T0 = rotationAndTranslation(0.7, Eigen::Vector3d(0.2, -1.0, 0.3), Eigen::Vector3d(1.2, -0.4, 1.6));
  // Mostly along the camera's optical axis (its z) at the start.
  f.camera.v_world = f.camera.T0.linear() * Eigen::Vector3d(0.05, -0.03, 0.8);
  f.camera.w_body = Eigen::Vector3d(0.3, 0.6, -0.2);
  std::filesystem::create_directories(f.dir + "/rgb");
  std::filesystem::create_directories(f.dir + "/depth");
  std::ofstream(f.dir + "/camera.txt") << "# fx fy cx cy\n70.5 71.5 39.5 29.25\n";
  {
    std::ofstream gt(f.dir + "/groundtruth.txt");
    gt << "# ground truth trajectory\n# timestamp tx ty tz qx qy qz qw\n";
    gt.precision(17);
    for (int i = -3; i <= 30; ++i)
    {
      const double tau = 0.003 + 0.01 * i;
      if (tau > 0.2 && tau < 0.29)  // a gap of 0.09 s: the image at 0.25 has no ground truth
        continue;
      const std::string stamp = fixed6(f.t0 + tau);
      writeTumPose(gt, stamp, f.camera.at(std::stod(stamp) - f.t0));
    }
  }
  std::ofstream rgb(f.dir + "/rgb.txt"), depth(f.dir + "/depth.txt");
  rgb << "# color images\n# timestamp filename\n";
  depth << "# depth images\n# timestamp filename\n";
  const double taus[] = { -0.05, 0.0, 1.0 / 30, 2.0 / 30, 3.0 / 30, 4.0 / 30, 0.25 };
  int k = 0;
  for (double tau : taus)
  {
    const std::string stamp = fixed6(f.t0 + tau);
    rgb << stamp << " rgb/" << stamp << ".png\n";
    const cv::Mat colour(60, 80, CV_8UC3, cv::Scalar(50 + 10 * k, 50 + 10 * k, 50 + 10 * k));
    cv::imwrite(f.dir + "/rgb/" + stamp + ".png", colour);
    const std::string dstamp = fixed6(f.t0 + tau + 0.005);
    depth << dstamp << " depth/" << dstamp << ".png\n";
    cv::imwrite(f.dir + "/depth/" + dstamp + ".png", cv::Mat(60, 80, CV_16U, cv::Scalar(7500 + 500 * k)));
    if (tau >= 0.0 && tau < 0.2)
      f.kept_stamps.push_back(std::stod(stamp));
    ++k;
  }
  return f;
}

// ---------------------------------------------------------------------------------------------
// KITTI odometry: sequences/SS with the ground truth in poses/SS.txt.

struct KittiFolder
{
  std::string dir;
  std::vector<Eigen::Isometry3d> T_world_camera;
  std::vector<double> stamps;
};

KittiFolder writeKittiFolder(const std::string& name, bool local_poses)
{
  KittiFolder f;
  const std::string root = freshDir(name);
  f.dir = root + "/sequences/07";
  std::filesystem::create_directories(f.dir + "/image_0");
  std::filesystem::create_directories(root + "/poses");
  std::ofstream(f.dir + "/calib.txt")
      << "P0: 7.070912e+02 0.000000e+00 6.018873e+02 0.000000e+00 0.000000e+00 7.070912e+02 1.831104e+02 "
         "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n"
         "P1: 7.070912e+02 0.000000e+00 6.018873e+02 -3.798145e+02 0.000000e+00 7.070912e+02 1.831104e+02 "
         "0.000000e+00 0.000000e+00 0.000000e+00 1.000000e+00 0.000000e+00\n";
  std::ofstream times(f.dir + "/times.txt");
  std::ofstream poses(local_poses ? f.dir + "/poses.txt" : root + "/poses/07.txt");
  poses.precision(17);
  for (int k = 0; k < 4; ++k)
  {
    // A car turning left while driving forward (camera z), with some pitch and roll.
    const Eigen::Isometry3d T = rotationAndTranslation(
        -0.04 * k, Eigen::Vector3d(0.05, 1.0, 0.1), Eigen::Vector3d(0.1 * k - 0.02 * k * k, 0.01 * k, 1.1 * k + 0.3));
    f.T_world_camera.push_back(T);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        poses << T.matrix()(r, c) << (r == 2 && c == 3 ? "\n" : " ");
    char stamp[32];
    std::snprintf(stamp, sizeof(stamp), "%e", 0.1036602 * k);
    times << stamp << "\n";
    f.stamps.push_back(std::stod(stamp));
    cv::imwrite(framePath(f.dir, "image_0", k), cv::Mat(32, 96, CV_8UC1, cv::Scalar(30 * k)));
  }
  return f;
}

// ---------------------------------------------------------------------------------------------
// EuRoC MAV: NAME/mav0 with cam0 and the state ground truth.

const uint64_t kEurocStart = 1403636579763555584ull;
const std::vector<double> kEurocDistortion = { -0.28340811, 0.07395907, 0.00019359, 1.76187114e-05 };

struct EurocFolder
{
  std::string dir;   // holds mav0/
  std::string mav0;
  Eigen::Isometry3d T_BS;
  ConstantVelocity body;  // tau = (stamp_ns - kEurocStart) * 1e-9
  std::vector<uint64_t> stamps_ns;
};

void writeSensorYaml(const std::string& path, const Eigen::Isometry3d& T_BS, int w, int h, const double K[4],
                     const std::vector<double>& d)
{
  std::ofstream y(path);
  y.precision(17);
  y << "%YAML:1.0\n# General sensor definitions.\nsensor_type: camera\ncomment: VI-Sensor cam0 (MT9M034)\n\n"
    << "# Sensor extrinsics wrt. the body-frame.\nT_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int i = 0; i < 16; ++i)
    y << T_BS.matrix()(i / 4, i % 4) << (i == 15 ? "]\n" : i % 4 == 3 ? ",\n         " : ", ");
  y << "\n# Camera specific definitions.\nrate_hz: 20\nresolution: [" << w << ", " << h << "]\n"
    << "camera_model: pinhole\nintrinsics: [" << K[0] << ", " << K[1] << ", " << K[2] << ", " << K[3]
    << "] #fu, fv, cu, cv\ndistortion_model: radial-tangential\ndistortion_coefficients: [" << d[0] << ", " << d[1]
    << ", " << d[2] << ", " << d[3] << "]\n";
}

EurocFolder writeEurocFolder(const std::string& name, int frames)
{
  EurocFolder f;
  f.dir = freshDir(name) + "/MH_test";
  f.mav0 = f.dir + "/mav0";
  std::filesystem::create_directories(f.mav0 + "/cam0/data");
  std::filesystem::create_directories(f.mav0 + "/state_groundtruth_estimate0");
  // Like EuRoC's cam0 mount: about 90 degrees about the body's z, a few centimetres off.
  f.T_BS = rotationAndTranslation(1.556, Eigen::Vector3d(0.013, -0.02, 1.0), Eigen::Vector3d(-0.0216, -0.0647, 0.0098));
  f.body.T0 = rotationAndTranslation(-0.9, Eigen::Vector3d(0.1, 0.3, 1.0), Eigen::Vector3d(4.69, -1.79, 0.78));
  f.body.v_world = Eigen::Vector3d(0.6, -0.25, 0.1);
  f.body.w_body = Eigen::Vector3d(-0.2, 0.4, 0.7);
  const double K[4] = { 64.5, 63.5, 31.75, 24.25 };
  writeSensorYaml(f.mav0 + "/cam0/sensor.yaml", f.T_BS, 64, 48, K, kEurocDistortion);
  {
    std::ofstream gt(f.mav0 + "/state_groundtruth_estimate0/data.csv");
    gt << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
          "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
          "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    gt.precision(17);
    for (int i = -4; i <= 10 * frames + 4; ++i)  // 200 Hz, 1.234567 ms after the image stamps
    {
      const int64_t ns = static_cast<int64_t>(kEurocStart) + 1234567 + 5000000ll * i;
      const Eigen::Isometry3d T = f.body.at((ns - static_cast<int64_t>(kEurocStart)) * 1e-9);
      const Eigen::Quaterniond q(T.linear());
      const Eigen::Vector3d p = T.translation();
      gt << ns << "," << p.x() << "," << p.y() << "," << p.z() << "," << q.w() << "," << q.x() << "," << q.y() << ","
         << q.z() << ",0.6,-0.25,0.1,0,0,0,0,0,0\n";
    }
  }
  std::ofstream list(f.mav0 + "/cam0/data.csv");
  list << "#timestamp [ns],filename\r\n";  // the files have DOS line ends
  for (int k = 0; k < frames; ++k)
  {
    const uint64_t ns = kEurocStart + 50000000ull * static_cast<uint64_t>(k);
    f.stamps_ns.push_back(ns);
    list << ns << "," << ns << ".png\r\n";
    cv::imwrite(f.mav0 + "/cam0/data/" + std::to_string(ns) + ".png", cv::Mat(48, 64, CV_8UC1, cv::Scalar(100)));
  }
  return f;
}
// The camera a reader reports: size and intrinsics.
void expectCamera(const PinholeCamera& c, int w, int h, double fx, double fy, double cx, double cy)
{
  EXPECT_EQ(c.width, w);
  EXPECT_EQ(c.height, h);
  EXPECT_DOUBLE_EQ(c.fx, fx);
  EXPECT_DOUBLE_EQ(c.fy, fy);
  EXPECT_DOUBLE_EQ(c.cx, cx);
  EXPECT_DOUBLE_EQ(c.cy, cy);
}
}  // namespace

TEST(DatasetReaders, InterpolatePoseIsLinearAndSlerp)
{
  std::vector<StampedPose> s(2);
  s[0].stamp = 10.0;
  s[1].stamp = 10.04;
  s[1].pose = rotationAndTranslation(0.4, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(4.0, 0.0, -2.0));
  Eigen::Isometry3d T;
  ASSERT_TRUE(interpolatePose(s, 10.01, 0.05, T));
  EXPECT_LT(poseError(T, rotationAndTranslation(0.1, Eigen::Vector3d::UnitZ(), Eigen::Vector3d(1.0, 0.0, -0.5))),
            1e-12);
  ASSERT_TRUE(interpolatePose(s, 10.04, 0.05, T));
  EXPECT_LT(poseError(T, s[1].pose), 1e-15);
  EXPECT_FALSE(interpolatePose(s, 9.99, 0.05, T));   // before the span
  EXPECT_FALSE(interpolatePose(s, 10.05, 0.05, T));  // after it
  EXPECT_FALSE(interpolatePose(s, 10.02, 0.03, T));  // in a gap longer than the maximum
}

TEST(DatasetReaders, TumFolderIsReadWithItsConventions)
{
  const TumFolder f = writeTumFolder("tum_seq");
  const std::unique_ptr<FrameSource> s = openSequence(f.dir, "tum", 0.0);
  const auto* tum = dynamic_cast<const TumReader*>(s.get());
  ASSERT_NE(tum, nullptr);
  ASSERT_EQ(s->size(), 5);
  EXPECT_EQ(tum->droppedFrames(), 2);  // one before the ground truth, one in its gap
  EXPECT_FALSE(tum->undistorter().active());
  const SequenceInfo& info = s->info();
  expectCamera(info.camera, 80, 60, 70.5, 71.5, 39.5, 29.25);
  EXPECT_NEAR(info.fps, 30.0, 0.01);
  EXPECT_EQ(info.trajectory, "tum_seq");
  EXPECT_LT(poseError(info.T_base_camera, cameraMount(0, 0, 0, 0)), 1e-15);
  ASSERT_TRUE(info.has_depth);
  for (int k = 0; k < s->size(); ++k)
  {
    const SequenceFrame& fr = info.frames[static_cast<size_t>(k)];
    EXPECT_EQ(fr.index, k);
    EXPECT_EQ(fr.stamp, f.kept_stamps[static_cast<size_t>(k)]);
    // The images' stamps lie between ground-truth samples: the interpolated pose is the
    // analytic one (constant velocity), and T_odom_base · T_base_camera is the camera's pose.
    const Eigen::Isometry3d expected = f.camera.at(fr.stamp - f.t0);
    EXPECT_LT(poseError(fr.T_odom_base * info.T_base_camera, expected), 1e-9) << "frame " << k;
    if (k > 0)
    {
      const SequenceFrame& prev = info.frames[static_cast<size_t>(k - 1)];
      EXPECT_LT((fr.motion - relativeMotion(prev.T_odom_base, fr.T_odom_base)).norm(), 1e-12);
      // The camera moves along its optical axis: base_link moves along its +x.
      EXPECT_GT(fr.motion[0], 3.0 * fr.motion.segment<2>(1).norm());
    }
    else
      EXPECT_EQ(fr.motion.norm(), 0.0);
    const cv::Mat im = s->image(k);
    ASSERT_EQ(im.type(), CV_8UC1);
    EXPECT_EQ(im.cols, 80);
    EXPECT_EQ(im.at<uint8_t>(7, 9), 60 + 10 * k);  // frame k is rgb.txt's line k + 1
    const cv::Mat d = s->depth(k);
    ASSERT_EQ(d.type(), CV_32F);
    EXPECT_NEAR(d.at<float>(30, 40), (7500 + 500 * (k + 1)) / 5000.0, 1e-6);
  }
  // Distortion coefficients in camera.txt: the reader undistorts to the same pinhole.
  std::ofstream(f.dir + "/camera.txt") << "70.5 71.5 39.5 29.25 0.2624 -0.9531 -0.0054 0.0026 1.1633\n";
  const TumReader distorted(f.dir);
  EXPECT_TRUE(distorted.undistorter().active());
  EXPECT_EQ(distorted.undistorter().coefficients().size(), 5u);
  EXPECT_DOUBLE_EQ(distorted.info().camera.fx, 70.5);
  EXPECT_EQ(distorted.image(0).size(), cv::Size(80, 60));
}

TEST(DatasetReaders, TumMalformedFilesAreNamed)
{
  const TumFolder f = writeTumFolder("tum_bad");
  int lines = 0;
  {
    std::ifstream in(f.dir + "/groundtruth.txt");
    for (std::string l; std::getline(in, l);)
      ++lines;
  }
  std::ofstream(f.dir + "/groundtruth.txt", std::ios::app) << "1305031103.5 1 2 3 0 0 0\n";
  expectError([&] { TumReader r(f.dir); }, { "groundtruth.txt line " + std::to_string(lines + 1), "8 columns" });
  std::filesystem::remove(f.dir + "/camera.txt");
  expectError([&] { TumReader r(f.dir); }, { "camera.txt" });
  std::ofstream(f.dir + "/calibration.txt") << "70 71 39.5\n";
  expectError([&] { TumReader r(f.dir); }, { "calibration.txt line 1" });
  const TumFolder g = writeTumFolder("tum_missing_image");
  std::filesystem::remove(g.dir + "/rgb/" + fixed6(g.t0 + 2.0 / 30) + ".png");
  const TumReader r(g.dir);
  expectError([&] { r.image(2); }, { fixed6(g.t0 + 2.0 / 30) + ".png" });
}

TEST(DatasetReaders, KittiSequenceIsReadWithItsConventions)
{
  for (bool local : { false, true })
  {
    const KittiFolder f = writeKittiFolder(local ? "kitti_local" : "kitti", local);
    const std::unique_ptr<FrameSource> s = openSequence(f.dir, "kitti", 0.0);
    ASSERT_EQ(s->size(), 4);
    const SequenceInfo& info = s->info();
    expectCamera(info.camera, 96, 32, 707.0912, 707.0912, 601.8873, 183.1104);
    EXPECT_EQ(info.trajectory, "07");
    EXPECT_FALSE(info.has_depth);
    EXPECT_THROW(s->depth(0), SequenceError);
    EXPECT_NEAR(info.fps, 1.0 / 0.1036602, 1e-3);
    EXPECT_LT(poseError(info.T_base_camera, cameraMount(0, 0, 0, 0)), 1e-15);
    for (int k = 0; k < 4; ++k)
    {
      const SequenceFrame& fr = info.frames[static_cast<size_t>(k)];
      EXPECT_EQ(fr.stamp, f.stamps[static_cast<size_t>(k)]);
      EXPECT_LT(poseError(fr.T_odom_base * info.T_base_camera, f.T_world_camera[static_cast<size_t>(k)]), 1e-12);
      if (k > 0)
      {
        const Vector6d m = relativeMotion(info.frames[static_cast<size_t>(k - 1)].T_odom_base, fr.T_odom_base);
        EXPECT_LT((fr.motion - m).norm(), 1e-12);
        // Driving forward along camera z is base_link +x; turning left is a positive yaw (base z).
        EXPECT_GT(fr.motion[0], 1.0);
        EXPECT_NEAR(fr.motion[5], 0.04, 0.01);
      }
      EXPECT_EQ(s->image(k).at<uint8_t>(5, 5), 30 * k);
    }
  }
}

TEST(DatasetReaders, KittiMalformedFilesAreNamed)
{
  const KittiFolder f = writeKittiFolder("kitti_bad", false);
  std::ofstream(f.dir + "/times.txt") << "0.0\n0.1\nzero point two\n0.3\n";
  expectError([&] { KittiReader r(f.dir); }, { "times.txt line 3", "not a number" });
  std::ofstream(f.dir + "/times.txt") << "0.0\n0.1\n0.2\n";
  expectError([&] { KittiReader r(f.dir); }, { "07.txt holds 4 poses", "times.txt" });
  std::ofstream(f.dir + "/times.txt") << "0.0\n0.1\n0.2\n0.3\n";
  std::ofstream(f.dir + "/poses.txt") << "1 0 0 0 0 1 0 0 0 0 1\n";
  expectError([&] { KittiReader r(f.dir); }, { "poses.txt line 1", "12 numbers" });
  std::filesystem::remove(f.dir + "/poses.txt");
  std::ofstream(f.dir + "/calib.txt") << "P1: 1 0 0 0 0 1 0 0 0 0 1 0\n";
  expectError([&] { KittiReader r(f.dir); }, { "calib.txt", "P0" });
  const KittiFolder g = writeKittiFolder("kitti_missing_image", false);
  std::filesystem::remove(framePath(g.dir, "image_0", 0));
  expectError([&] { KittiReader r(g.dir); }, { "image_0/000000.png" });
}

TEST(DatasetReaders, EurocSequenceIsReadWithItsConventions)
{
  const EurocFolder f = writeEurocFolder("euroc", 4);
  const std::unique_ptr<FrameSource> s = openSequence(f.dir, "euroc", 0.0);
  ASSERT_EQ(s->size(), 4);
  const SequenceInfo& info = s->info();
  expectCamera(info.camera, 64, 48, 64.5, 63.5, 31.75, 24.25);
  EXPECT_NEAR(info.fps, 20.0, 1e-3);
  EXPECT_EQ(info.trajectory, "MH_test");
  EXPECT_FALSE(info.has_depth);
  EXPECT_THROW(s->depth(0), SequenceError);
  // base_link is the body frame: T_base_camera is T_BS (far from the identity).
  EXPECT_GT(poseError(f.T_BS, Eigen::Isometry3d::Identity()), 1.0);
  EXPECT_LT(poseError(info.T_base_camera, f.T_BS), 1e-12);
  const auto* euroc = dynamic_cast<const EurocReader*>(s.get());
  ASSERT_NE(euroc, nullptr);
  EXPECT_EQ(euroc->droppedFrames(), 0);
  EXPECT_EQ(euroc->undistorter().coefficients(), kEurocDistortion);
  for (int k = 0; k < 4; ++k)
  {
    const SequenceFrame& fr = info.frames[static_cast<size_t>(k)];
    const uint64_t ns = f.stamps_ns[static_cast<size_t>(k)];
    EXPECT_NEAR(fr.stamp, static_cast<double>(ns) * 1e-9, 5e-7);
    EXPECT_NEAR(fr.stamp - info.frames[0].stamp, 0.05 * k, 1e-6);
    // Ground truth at 200 Hz between the image stamps, interpolated: the body's analytic pose.
    const Eigen::Isometry3d T_world_body = f.body.at(static_cast<double>(ns - kEurocStart) * 1e-9);
    EXPECT_LT(poseError(fr.T_odom_base, T_world_body), 2e-6) << "frame " << k;
    EXPECT_LT(poseError(fr.T_odom_base * info.T_base_camera, T_world_body * f.T_BS), 2e-6);
    if (k > 0)
    {
      const Vector6d m = relativeMotion(info.frames[static_cast<size_t>(k - 1)].T_odom_base, fr.T_odom_base);
      EXPECT_LT((fr.motion - m).norm(), 1e-12);
      const Vector6d analytic = relativeMotion(f.body.at((ns - kEurocStart) * 1e-9 - 0.05), T_world_body);
      EXPECT_LT((fr.motion - analytic).norm(), 2e-6);
    }
    EXPECT_EQ(s->image(k).size(), cv::Size(64, 48));
  }
  // The mav0 folder itself, with a TUM-format body ground truth (seconds) named explicitly.
  const std::string tum = f.dir + "/body_tum.txt";
  {
    std::ofstream out(tum);
    out.precision(17);
    for (int i = -2; i <= 20; ++i)
    {
      const int64_t ns = static_cast<int64_t>(kEurocStart) + 3000000 + 10000000ll * i;
      char stamp[40];
      std::snprintf(stamp, sizeof(stamp), "%lld.%09lld", static_cast<long long>(ns / 1000000000),
                    static_cast<long long>(ns % 1000000000));
      writeTumPose(out, stamp, f.body.at((ns - static_cast<int64_t>(kEurocStart)) * 1e-9));
    }
  }
  const EurocReader r(f.mav0, tum);
  ASSERT_EQ(r.size(), 4);
  EXPECT_EQ(r.info().trajectory, "MH_test");
  for (int k = 0; k < 4; ++k)
    EXPECT_LT(poseError(r.info().frames[static_cast<size_t>(k)].T_odom_base,
                        info.frames[static_cast<size_t>(k)].T_odom_base),
              4e-6);
}

TEST(DatasetReaders, EurocImagesAreUndistorted)
{
  // A pinhole image of a fronto-parallel checkerboard (blurred, so that resampling is accurate),
  // distorted with EuRoC's cam0 coefficients: each distorted pixel samples the pinhole image at
  // its undistorted location.
  const int w = 320, h = 240;
  const double K[4] = { 200.0, 198.0, 161.3, 118.7 };
  cv::Mat pattern(h, w, CV_32F);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      pattern.at<float>(y, x) = ((x / 20 + y / 20) % 2) ? 210.0f : 40.0f;
  cv::GaussianBlur(pattern, pattern, cv::Size(0, 0), 2.5);
  const cv::Matx33d Km(K[0], 0, K[2], 0, K[1], K[3], 0, 0, 1);
  std::vector<cv::Point2f> distorted_px, pinhole_px;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      distorted_px.emplace_back(static_cast<float>(x), static_cast<float>(y));
  cv::undistortPoints(distorted_px, pinhole_px, Km, kEurocDistortion, cv::noArray(), Km,
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  cv::Mat map_x(h, w, CV_32F), map_y(h, w, CV_32F);
  for (int i = 0; i < w * h; ++i)
  {
    map_x.at<float>(i / w, i % w) = pinhole_px[static_cast<size_t>(i)].x;
    map_y.at<float>(i / w, i % w) = pinhole_px[static_cast<size_t>(i)].y;
  }
  cv::Mat distorted, distorted8, pattern8;
  cv::remap(pattern, distorted, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  distorted.convertTo(distorted8, CV_8U);
  pattern.convertTo(pattern8, CV_8U);

  EurocFolder f = writeEurocFolder("euroc_distorted", 3);
  writeSensorYaml(f.mav0 + "/cam0/sensor.yaml", f.T_BS, w, h, K, kEurocDistortion);
  for (int k : { 0, 1 })
    ASSERT_TRUE(cv::imwrite(f.mav0 + "/cam0/data/" + std::to_string(f.stamps_ns[k]) + ".png", distorted8));
  const EurocReader r(f.dir);
  EXPECT_TRUE(r.undistorter().active());
  const cv::Mat undistorted = r.image(1);
  ASSERT_EQ(undistorted.size(), cv::Size(w, h));
  const cv::Rect inner(12, 12, w - 24, h - 24);
  auto mad = [&](const cv::Mat& a) {
    cv::Mat d;
    cv::absdiff(a(inner), pattern8(inner), d);
    return cv::mean(d)[0];
  };
  const double after = mad(undistorted);
  const double before = mad(distorted8);  // negative control: the image as stored
  // What remains is resampling (twice bilinear; the periphery is compressed in the distorted
  // image): measured 0.9 DN, against 56 DN for the image as stored.
  EXPECT_LT(after, 1.5);
  EXPECT_GT(before, 20.0 * after);
  EXPECT_GT(before, 20.0);
  // Frame 2 is still the 64×48 image of writeEurocFolder: not the camera's size.
  expectError([&] { r.image(2); }, { std::to_string(f.stamps_ns[2]) + ".png", "320x240" });
}

TEST(DatasetReaders, EurocMalformedFilesAreNamed)
{
  const EurocFolder f = writeEurocFolder("euroc_bad", 3);
  std::ofstream(f.mav0 + "/cam0/data.csv", std::ios::app) << "1403636579913555584\r\n";
  expectError([&] { EurocReader r(f.dir); }, { "cam0/data.csv line 5", "timestamp [ns],filename" });
  std::ofstream(f.mav0 + "/state_groundtruth_estimate0/data.csv", std::ios::app) << "1403636580013555584,1,2,3,1,0\n";
  expectError([&] { EurocReader r(f.dir); }, { "state_groundtruth_estimate0/data.csv line", "8 columns" });
  std::ofstream(f.mav0 + "/cam0/sensor.yaml") << "%YAML:1.0\nT_BS:\n  rows: 4\n  data: [1, 0, 0, 0]\n";
  expectError([&] { EurocReader r(f.dir); }, { "sensor.yaml line 2", "T_BS", "16 numbers" });
  std::ofstream(f.mav0 + "/cam0/sensor.yaml")
      << "%YAML:1.0\nT_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\nresolution: [64, 48]\n";
  expectError([&] { EurocReader r(f.dir); }, { "sensor.yaml has no 'intrinsics'" });
  // A resolution beyond int's range was converted to int (undefined; UBSan stopped the sequence
  // fuzz harness there, fuzz/corpus/sequence/euroc_resolution_3e12), as was a fractional one.
  const double K[4] = { 64.5, 63.5, 31.75, 24.25 };
  for (const auto& wh : { std::pair<double, double>{ 3333333333752.0, 60.0 }, { 64.5, 48.0 }, { -64.0, 48.0 } })
  {
    std::ofstream y(f.mav0 + "/cam0/sensor.yaml");
    y.precision(17);
    y << "%YAML:1.0\nT_BS:\n  data: [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\nresolution: [" << wh.first
      << ", " << wh.second << "]\nintrinsics: [" << K[0] << ", " << K[1] << ", " << K[2] << ", " << K[3] << "]\n";
    y.close();
    expectError([&] { EurocReader r(f.dir); }, { "sensor.yaml holds an invalid resolution or intrinsics" });
  }
  expectError([&] { EurocReader r(testing::TempDir() + "/no_such_euroc"); }, { "mav0/cam0/data.csv" });
}
