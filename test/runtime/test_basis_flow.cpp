#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/basis_flow.h"
#include "hfr_egomotion/runtime/geometry.h"

using namespace hfr_egomotion;

namespace
{
PinholeCamera testCamera()
{
  PinholeCamera c;
  c.width = 320;
  c.height = 240;
  c.fx = 300.0;
  c.fy = 290.0;
  c.cx = 161.0;
  c.cy = 118.0;
  return c;
}

// Flow of a static point at pixel (x, y) and depth Z when base_link moves by the twist ξ
// (small): project it before and after, by finite differences.
Eigen::Vector2d projectedFlow(const PinholeCamera& c, const Eigen::Isometry3d& T_bc, double x, double y, double Z,
                              const Vector6d& xi)
{
  const Eigen::Vector3d Xc(Z * (x - c.cx) / c.fx, Z * (y - c.cy) / c.fy, Z);
  const Eigen::Vector3d Xb = T_bc * Xc;
  auto project = [&](const Vector6d& t) {
    const Eigen::Vector3d Xc2 = T_bc.inverse() * (expSE3(t).inverse() * Xb);
    return Eigen::Vector2d(c.fx * Xc2.x() / Xc2.z() + c.cx, c.fy * Xc2.y() / Xc2.z() + c.cy);
  };
  return (project(xi) - project(-xi)) / 2.0;
}

/// A ground-plane analytic basis known to max_range, the rest at far_depth, spread 2.
AnalyticBasisConfig groundPlaneConfig(double max_range, double far_depth, int cols, int rows)
{
  AnalyticBasisConfig c;
  c.translation_model = "ground_plane";
  c.max_range = max_range;
  c.far_depth = far_depth;
  c.depth_spread = 2.0;
  c.grid_cols = cols;
  c.grid_rows = rows;
  return c;
}

std::string tempPath(const std::string& name)
{
  return testing::TempDir() + "/" + name;
}
}  // namespace

TEST(BasisFlow, AnalyticBasesMatchProjectionOfMovingPoints)
{
  const PinholeCamera cam = testCamera();
  // A pitched camera mounted ahead of the axle, a little to the left.
  const Eigen::Isometry3d T_bc = cameraMount(0.3, 0.05, 0.4, 0.15);
  const double Z = 2.5;
  const BasisFlowField f =
      BasisFlowField::analytic(cam, T_bc, allDofs(), 17, 13, constantInverseDepth(Z), "test");
  const double eps = 1e-6;
  double worst_node = 0.0, worst_mid = 0.0;
  for (int d = 0; d < 6; ++d)
  {
    Vector6d xi = Vector6d::Zero();
    xi[d] = eps;
    Eigen::VectorXd y = Eigen::VectorXd::Zero(6);
    y[d] = eps;
    for (int j = 0; j < f.gridRows(); j += 2)
    {
      for (int i = 0; i < f.gridCols(); i += 2)
      {
        const double x = f.nodeX(i), yy = f.nodeY(j);
        const Eigen::Vector2d fd = projectedFlow(cam, T_bc, x, yy, Z, xi);
        worst_node = std::max(worst_node, (f.flow(x, yy, y) - fd).norm() / std::max(fd.norm(), 1e-3 * eps));
        // Between nodes the bilinear sample approximates the smooth analytic flow.
        const double xm = x + 0.5 * (f.nodeX(1) - f.nodeX(0)), ym = yy + 0.5 * (f.nodeY(1) - f.nodeY(0));
        if (xm < cam.width - 1 && ym < cam.height - 1)
        {
          const Eigen::Vector2d fm = projectedFlow(cam, T_bc, xm, ym, Z, xi);
          worst_mid = std::max(worst_mid, (f.flow(xm, ym, y) - fm).norm() / (std::max(fm.norm(), 1e-3 * eps)));
        }
      }
    }
  }
  EXPECT_LT(worst_node, 1e-5);
  EXPECT_LT(worst_mid, 0.02);
  // Yaw of a camera ahead of the axle moves it sideways: the yaw basis depends on depth.
  const BasisFlowField near =
      BasisFlowField::analytic(cam, T_bc, { Dof::Wz }, 17, 13, constantInverseDepth(0.5), "test");
  const BasisFlowField far = BasisFlowField::analytic(cam, T_bc, { Dof::Wz }, 17, 13, constantInverseDepth(50.0), "test");
  // Near the image centre the sideways speed 0.3·ω gives u = fx·0.3·ρ per radian.
  const double expected = cam.fx * 0.3 * (1.0 / 0.5 - 1.0 / 50.0);
  EXPECT_NEAR(std::abs(near.node(8, 6)(0, 0) - far.node(8, 6)(0, 0)), expected, 0.05 * expected);
}

TEST(BasisFlow, GroundPlaneInverseDepthIsTheFloorUnderTheRobot)
{
  const PinholeCamera cam = testCamera();
  const Eigen::Isometry3d T_bc = cameraMount(0.2, 0.0, 0.4, 0.2);
  const auto rho = groundPlaneInverseDepth(cam, T_bc, 20.0);
  for (double y : { 130.0, 180.0, 239.0 })
  {
    for (double x : { 0.0, 160.0, 319.0 })
    {
      const Eigen::Vector3d ray((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d dir = T_bc.linear() * ray;
      ASSERT_LT(dir.z(), 0.0);
      const double t = -T_bc.translation().z() / dir.z();  // optical depth of the floor point
      EXPECT_NEAR(rho(x, y), 1.0 / t, 1e-9);
    }
  }
  // Above the horizon: the far range.
  EXPECT_NEAR(rho(160.0, 0.0), 1.0 / 20.0, 1e-12);
}

TEST(BasisFlow, TheGroundPlaneBasisIsSureOfTheGroundOnly)
{
  const PinholeCamera cam = testCamera();
  const Eigen::Isometry3d T_bc = cameraMount(0.2, 0.0, 0.4, 0.2);
  AnalyticBasisConfig c = groundPlaneConfig(20.0, 20.0, 9, 7);
  c.ground_spread = 0.1;
  const BasisFlowField b = makeAnalyticBasis(cam, T_bc, c, "test");
  ASSERT_EQ(b.translation_rel_var.size(), 63u);
  const auto rho = groundPlaneInverseDepth(cam, T_bc, c.max_range);
  int ground = 0, rest = 0;
  for (int j = 0; j < c.grid_rows; ++j)
    for (int i = 0; i < c.grid_cols; ++i)
    {
      const bool on_ground = rho(b.nodeX(i), b.nodeY(j)) > 1.0 / c.max_range;
      EXPECT_FLOAT_EQ(b.translation_rel_var[static_cast<size_t>(j) * c.grid_cols + i], on_ground ? 0.01f : 4.0f);
      (on_ground ? ground : rest) += 1;
    }
  EXPECT_GT(ground, 9);  // the camera pitches down: most rows see the floor
  EXPECT_GT(rest, 0);
  // The constant-depth scene has no ground: one spread everywhere; without a spread, none.
  c.translation_model = "constant_depth";
  for (float v : makeAnalyticBasis(cam, T_bc, c, "test").translation_rel_var)
    EXPECT_FLOAT_EQ(v, 4.0f);
  c.depth_spread = 0.0;
  EXPECT_TRUE(makeAnalyticBasis(cam, T_bc, c, "test").translation_rel_var.empty());
}

TEST(BasisFlow, TheGroundPlaneBasisPutsTheSceneBeyondTheKnownGroundAtTheFarDepth)
{
  // The ground is known to max_range (ground_spread there); beyond it the ground keeps the
  // plane's depth up to far_depth, and rays above the horizon take far_depth: each node's flow of
  // a forward step is that of a point at that depth.
  const PinholeCamera cam = testCamera();
  const Eigen::Isometry3d T_bc = cameraMount(0.2, 0.0, 0.4, 0.05);
  AnalyticBasisConfig c = groundPlaneConfig(3.0, 12.0, 9, 13);
  c.dofs = "vx,wz";
  const BasisFlowField b = makeAnalyticBasis(cam, T_bc, c, "test");
  const Eigen::Matrix3d R = T_bc.linear();
  const double eps = 1e-6;
  Vector6d xi = Vector6d::Zero();
  xi[0] = eps;
  int known = 0, far_ground = 0, above = 0;
  for (int j = 0; j < c.grid_rows; ++j)
    for (int i = 0; i < c.grid_cols; ++i)
    {
      const double x = b.nodeX(i), y = b.nodeY(j);
      const double down = -(R * Eigen::Vector3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1.0)).z();
      const double plane = down > 0.0 ? T_bc.translation().z() / down : 1e9;  // the ground's optical depth
      const double Z = std::min(plane, c.far_depth);
      const Eigen::Vector2d want = projectedFlow(cam, T_bc, x, y, Z, xi) / eps;
      const Eigen::Vector2f got = b.node(i, j).col(0);
      if (want.norm() > 1e-3)
        EXPECT_NEAR((got.cast<double>() - want).norm() / want.norm(), 0.0, 1e-4) << "node " << i << "," << j;
      const float var = b.translation_rel_var[static_cast<size_t>(j) * c.grid_cols + i];
      EXPECT_FLOAT_EQ(var, plane < c.max_range ? 0.01f : 4.0f) << "node " << i << "," << j;
      (plane < c.max_range ? known : plane < c.far_depth ? far_ground : above) += 1;
    }
  EXPECT_GT(known, 0);
  EXPECT_GT(far_ground, 0);
  EXPECT_GT(above, 0);
  // A far depth nearer than the known ground is refused, by name.
  c.far_depth = 2.0;
  try
  {
    makeAnalyticBasis(cam, T_bc, c, "test");
    ADD_FAILURE() << "far_depth below max_range was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("far_depth"), std::string::npos) << e.what();
  }
  c.translation_model = "constant_depth";  // no ground: no far depth to check
  EXPECT_NO_THROW(makeAnalyticBasis(cam, T_bc, c, "test"));
}

TEST(BasisFlow, SampleIsExactAtNodesAndBilinearBetween)
{
  BasisFlowField f(testCamera(), Eigen::Isometry3d::Identity(), { Dof::Vx, Dof::Wz }, 5, 4);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-100.f, 100.f);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 5; ++i)
      for (int d = 0; d < 2; ++d)
        for (int c = 0; c < 2; ++c)
          f.node(i, j)(c, d) = u(rng);
  float s[4];
  f.sample(f.nodeX(2), f.nodeY(1), s);
  EXPECT_FLOAT_EQ(s[0], f.node(2, 1)(0, 0));  // u of vx
  EXPECT_FLOAT_EQ(s[1], f.node(2, 1)(1, 0));  // v of vx
  EXPECT_FLOAT_EQ(s[3], f.node(2, 1)(1, 1));  // v of wz
  const double x = 0.25 * f.nodeX(1) + 0.75 * f.nodeX(2), y = 0.5 * (f.nodeY(2) + f.nodeY(3));
  f.sample(x, y, s);
  const float expect = 0.5f * (0.25f * f.node(1, 2)(0, 1) + 0.75f * f.node(2, 2)(0, 1)) +
                       0.5f * (0.25f * f.node(1, 3)(0, 1) + 0.75f * f.node(2, 3)(0, 1));
  EXPECT_NEAR(s[2], expect, 1e-3);
}

TEST(BasisFlow, FileRoundTripsExactly)
{
  BasisFlowField f = BasisFlowField::analytic(testCamera(), cameraMount(0.1, 0.0, 0.4, 0.05), pioneerDofs(), 9, 7,
                                              constantInverseDepth(1.7), "round-trip test \"quoted\"");
  f.translation_rel_var.assign(static_cast<size_t>(9 * 7), 0.0f);
  for (size_t i = 0; i < f.translation_rel_var.size(); ++i)
    f.translation_rel_var[i] = static_cast<float>(1.0 / (3.0 + i));
  f.covariance_model.hessian_scale << 1.0 / 3.0, 7.25, 11.0;
  f.covariance_model.motion_coeff(0, 2) = 1e-7 / 3.0;
  f.covariance_model.source = "calibrated";
  const std::string p = tempPath("roundtrip_basis.json");
  f.save(p);
  const BasisFlowField g = BasisFlowField::load(p);
  EXPECT_TRUE(f == g);
  EXPECT_EQ(g.dofs(), pioneerDofs());
  EXPECT_EQ(g.provenance, f.provenance);
  // The file is plain JSON a Python user can read with the standard library.
  std::ifstream in(p);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"format\": \"hfr_egomotion_basis\""), std::string::npos);
  EXPECT_NE(text.find("\"dofs\""), std::string::npos);
}

TEST(BasisFlow, CorruptOrTruncatedFilesGiveClearErrors)
{
  const BasisFlowField f =
      BasisFlowField::analytic(testCamera(), Eigen::Isometry3d::Identity(), allDofs(), 9, 7, constantInverseDepth(2.0), "t");
  const std::string good = tempPath("good_basis.json");
  f.save(good);
  std::ifstream in(good);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());

  auto expectError = [](const std::string& path, const std::string& needle) {
    try
    {
      BasisFlowField::load(path);
      ADD_FAILURE() << "no error for " << path;
    }
    catch (const BasisFileError& e)
    {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
      EXPECT_NE(msg.find(needle), std::string::npos) << msg;
    }
  };
  const std::string trunc = tempPath("truncated_basis.json");
  std::ofstream(trunc) << text.substr(0, text.size() / 2);
  expectError(trunc, "corrupt or truncated");

  const std::string garbage = tempPath("garbage_basis.json");
  std::ofstream(garbage) << "\x01\x02 not json at all";
  expectError(garbage, "basis file");

  std::string no_w = text;
  const size_t pos = no_w.find("\"W\"");
  ASSERT_NE(pos, std::string::npos);
  no_w.replace(pos, 3, "\"X\"");
  const std::string missing = tempPath("missing_w_basis.json");
  std::ofstream(missing) << no_w;
  expectError(missing, "lacks 'W'");

  std::string bad_dof = text;
  const size_t dp = bad_dof.find("\"wz\"");
  ASSERT_NE(dp, std::string::npos);
  bad_dof.replace(dp, 4, "\"qq\"");
  const std::string baddof = tempPath("bad_dof_basis.json");
  std::ofstream(baddof) << bad_dof;
  expectError(baddof, "unknown degree of freedom");

  // A matrix whose declared size is not the grid's is refused before anything is allocated (a
  // fuzzed file asked OpenCV for 64 GB this way).
  std::string huge = text;
  const size_t wp = huge.find("\"rows\"", huge.find("\"W\""));
  ASSERT_NE(wp, std::string::npos);
  huge.replace(wp, huge.find(',', wp) - wp, "\"rows\": 1000000000");
  const std::string huge_w = tempPath("huge_w_basis.json");
  std::ofstream(huge_w) << huge;
  expectError(huge_w, "'W' is not a 63x12 matrix");

  expectError(tempPath("does_not_exist.json"), "cannot open");
}

TEST(BasisFlow, DofNamesParse)
{
  EXPECT_EQ(parseDofs("pioneer"), (std::vector<Dof>{ Dof::Vx, Dof::Wy, Dof::Wz }));
  EXPECT_EQ(parseDofs("6dof").size(), 6u);
  EXPECT_EQ(parseDofs("ground_vehicle"), (std::vector<Dof>{ Dof::Vx, Dof::Vz, Dof::Wx, Dof::Wy, Dof::Wz }));
  EXPECT_EQ(parseDofs("wz,vx"), (std::vector<Dof>{ Dof::Vx, Dof::Wz }));
  EXPECT_THROW(parseDofs("vx,vx"), std::invalid_argument);
  EXPECT_THROW(parseDofs("forward"), std::invalid_argument);
}

TEST(BasisFlow, ResampledFieldPredictsTheSameFlowInSmallImages)
{
  const PinholeCamera cam = testCamera();
  const BasisFlowField f =
      BasisFlowField::analytic(cam, cameraMount(0.1, 0.0, 0.4, 0.1), allDofs(), 33, 33, constantInverseDepth(3.0), "t");
  const BasisFlowField h = f.resampled(2);
  EXPECT_EQ(h.imageWidth(), 160);
  EXPECT_NEAR(h.camera().fx, cam.fx / 2, 1e-12);
  Eigen::VectorXd y(6);
  y << 0.01, 0.002, -0.003, 0.004, -0.005, 0.006;
  // Pixel (x, y) of the half-size image is (2x + 0.5, 2y + 0.5) at full size; flow halves.
  for (double x : { 10.0, 80.0, 150.0 })
    for (double yy : { 5.0, 60.0, 110.0 })
      EXPECT_LT((h.flow(x, yy, y) - 0.5 * f.flow(2 * x + 0.5, 2 * yy + 0.5, y)).norm(),
                0.01 * f.flow(2 * x + 0.5, 2 * yy + 0.5, y).norm() + 1e-4);
}

TEST(BasisFlow, TheWarpIntegratedAlongThePathFollowsAFrameOfLargeMotion)
{
  // The street's camera (1024x320, 80 deg wide, 1 m ahead of the axle at 1.6 m) over a frame of
  // a car at 10 Hz: 1.2 m forward and a 3 deg turn, one constant twist. The road's points, where
  // the ground-plane basis knows their depth, move by the exact projection's displacement; the
  // basis's flow at a point's start is first order in the motion; the flow integrated along the
  // point's path (NodeFlowField) follows the road's rows as the point crosses them.
  PinholeCamera cam;
  cam.width = 1024;
  cam.height = 320;
  cam.fx = cam.fy = 512.0 / std::tan(40.0 * M_PI / 180.0);
  cam.cx = 511.5;
  cam.cy = 159.5;
  const Eigen::Isometry3d T_bc = cameraMount(1.0, 0.0, 1.6, 0.0);
  const BasisFlowField f = BasisFlowField::analytic(cam, T_bc, { Dof::Vx, Dof::Wz }, 65, 21,
                                                    groundPlaneInverseDepth(cam, T_bc, 60.0), "test");
  Vector6d xi = Vector6d::Zero();
  xi[0] = 1.2;
  xi[5] = 3.0 * M_PI / 180.0;
  Eigen::VectorXd y(2);
  y << xi[0], xi[5];
  std::vector<float> uv(static_cast<size_t>(f.gridCols()) * f.gridRows() * 2);
  for (int j = 0; j < f.gridRows(); ++j)
    for (int i = 0; i < f.gridCols(); ++i)
    {
      const Eigen::Vector2d u = f.flow(f.nodeX(i), f.nodeY(j), y);
      uv[(static_cast<size_t>(j) * f.gridCols() + i) * 2] = static_cast<float>(u.x());
      uv[(static_cast<size_t>(j) * f.gridCols() + i) * 2 + 1] = static_cast<float>(u.y());
    }
  NodeFlowField field;
  field.uv = uv.data();
  field.cols = f.gridCols();
  field.rows = f.gridRows();
  field.step_x = f.nodeX(1);
  field.step_y = f.nodeY(1);
  std::vector<double> linear, integrated;
  for (int j = 0; j < f.gridRows(); ++j)
    for (int i = 0; i < f.gridCols(); ++i)
    {
      const double x = f.nodeX(i), yy = f.nodeY(j);
      if (yy < cam.cy + 40.0)
        continue;  // the road: 7 deg below the horizon and more (26 m and nearer)
      const Eigen::Vector3d ray((x - cam.cx) / cam.fx, (yy - cam.cy) / cam.fy, 1.0);
      const Eigen::Vector3d d = T_bc.linear() * ray;
      const Eigen::Vector3d Xb = T_bc.translation() - T_bc.translation().z() / d.z() * d;
      const Eigen::Vector3d Xc = T_bc.inverse() * (expSE3(xi).inverse() * Xb);
      const Eigen::Vector2d exact(cam.fx * Xc.x() / Xc.z() + cam.cx - x, cam.fy * Xc.y() / Xc.z() + cam.cy - yy);
      if (!(x + exact.x() >= 0.0 && x + exact.x() <= cam.width - 1 && yy + exact.y() <= cam.height - 1))
        continue;  // it leaves the image
      double dx, dy;
      field.displacement(x, yy, 0, dx, dy);
      EXPECT_NEAR((Eigen::Vector2d(dx, dy) - f.flow(x, yy, y)).norm(), 0.0, 1e-3);  // 0 steps: the flow
      linear.push_back((Eigen::Vector2d(dx, dy) - exact).norm());
      field.displacement(x, yy, 1, dx, dy);
      integrated.push_back((Eigen::Vector2d(dx, dy) - exact).norm());
    }
  ASSERT_GT(linear.size(), 200u);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  const double worst_linear = *std::max_element(linear.begin(), linear.end());
  const double worst_integrated = *std::max_element(integrated.begin(), integrated.end());
  std::cerr << "the road's displacement error over the frame, px: the flow at the start " << median(linear)
            << " median, " << worst_linear << " worst; integrated in one midpoint step " << median(integrated)
            << ", " << worst_integrated << "\n";
  // Measured: 3.18 px on median and 22.4 worst with the flow at the start, 0.23 and 3.3 px
  // integrated. The worst are the nearest rows' points on the outer side of the turn, which move
  // by 80-120 px: one midpoint step follows them to 1.5-3 px.
  EXPECT_GT(median(linear), 1.0);
  EXPECT_LT(median(integrated), 0.1 * median(linear));
  EXPECT_LT(worst_integrated, 0.2 * worst_linear);
}
