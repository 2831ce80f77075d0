// The core allocates nothing per frame: after a first frame has sized every buffer, grey
// conversion, the pyramid and the estimate of the next frame make no heap allocation. This
// binary counts malloc-family calls (OpenCV and Eigen allocate through them, operator new too).
#include <atomic>
#include <cstdlib>
#include <malloc.h>

#include <gtest/gtest.h>

#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/depth_filter.h"
#include "../test_support.h"

extern "C" void* __libc_malloc(size_t);
extern "C" void* __libc_calloc(size_t, size_t);
extern "C" void* __libc_realloc(void*, size_t);
extern "C" void* __libc_memalign(size_t, size_t);

namespace
{
// Instrumentation of this test binary only: whether to count, and how many were made.
std::atomic<bool> counting{ false };
std::atomic<long> allocations{ 0 };
void note()
{
  if (counting.load(std::memory_order_relaxed))
    allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

extern "C" void* malloc(size_t n)
{
  note();
  return __libc_malloc(n);
}
extern "C" void* calloc(size_t n, size_t s)
{
  note();
  return __libc_calloc(n, s);
}
extern "C" void* realloc(void* p, size_t n)
{
  note();
  return __libc_realloc(p, n);
}
extern "C" int posix_memalign(void** out, size_t align, size_t n)
{
  note();
  *out = __libc_memalign(align, n);
  return *out ? 0 : ENOMEM;
}
extern "C" void* aligned_alloc(size_t align, size_t n)
{
  note();
  return __libc_memalign(align, n);
}

using namespace hfr_egomotion;

TEST(Allocation, ASteadyStateFrameAllocatesNothing)
{
  RenderConfig c = test::smallConfig(TrajectoryType::Pioneer, 61, 3);
  const auto frames = test::render(c, false);
  // Allocations of a third frame's pyramid and estimate from 8-bit frames, after two frames
  // have sized every buffer (-1 when an estimate is flagged).
  auto steadyFrameAllocations = [&frames](EgomotionEstimator& est, const EstimatorConfig& config) -> long {
    FramePyramid a, b;
    buildSchedulePyramid(config, frames[0].image, a);
    buildSchedulePyramid(config, frames[1].image, b);
    if (!est.estimate(a, b).valid)
      return -1;
    allocations = 0;
    counting = true;
    buildSchedulePyramid(config, frames[2].image, a);
    const MotionEstimate e = est.estimate(b, a);
    counting = false;
    return e.valid ? allocations.load() : -1;
  };
  for (const std::vector<Dof>& dofs : { pioneerDofs(), allDofs() })
  {
    BasisFlowField basis =
        BasisFlowField::analytic(c.camera(), c.baseToCamera(), dofs, 33, 33, constantInverseDepth(2.0), "test");
    basis.translation_rel_var.assign(33 * 33, 0.01f);
    EgomotionEstimator est(basis, EstimatorConfig());
    const int levels = EstimatorConfig().pyramidLevels();
    cv::Mat gray;
    FramePyramid prev, cur;
    toGrayFloat(frames[0].image, PixelEncoding::Mono8, gray);
    prev.build(gray, levels);
    toGrayFloat(frames[1].image, PixelEncoding::Mono8, gray);
    cur.build(gray, levels);
    MotionEstimate first = est.estimate(prev, cur);  // sizes every buffer
    ASSERT_TRUE(first.valid);

    allocations = 0;
    counting = true;
    toGrayFloat(frames[2].image, PixelEncoding::Mono8, gray);
    prev.build(gray, levels);
    const MotionEstimate e = est.estimate(cur, prev);
    counting = false;
    EXPECT_TRUE(e.valid);
    EXPECT_EQ(allocations.load(), 0) << dofs.size() << " DOF";

    // The same from 8-bit frames, the levels below the schedule's finest not computed (as the
    // gradient nodelet and the tools build them).
    const EstimatorConfig config;
    EXPECT_EQ(steadyFrameAllocations(est, config), 0)
        << dofs.size() << " DOF, 8-bit frames from level " << config.finestLevel();
  }
  // The 30 Hz set: its depth feedback rewrites the basis after every frame, in place.
  const EstimatorConfig slow = EstimatorConfig::forFrameRate(30.0);
  ASSERT_TRUE(slow.depth_filter);
  EgomotionEstimator est(
      BasisFlowField::analytic(c.camera(), c.baseToCamera(), allDofs(), 33, 33, constantInverseDepth(2.0), "test"),
      slow);
  ASSERT_NE(est.depthFilter(), nullptr);
  EXPECT_EQ(steadyFrameAllocations(est, slow), 0) << "30 Hz set with depth feedback";
  // A ground-plane start: the feedback's ground scale and its passes too.
  AnalyticBasisConfig ac;
  ac.translation_model = "ground_plane";
  ac.depth_spread = 2.0;
  EgomotionEstimator ground(makeAnalyticBasis(c.camera(), c.baseToCamera(), ac, "test"), slow);
  EXPECT_EQ(steadyFrameAllocations(ground, slow), 0) << "30 Hz set, ground-plane start";
  EXPECT_GT(ground.depthFilter()->groundScaleVariance(), 0.0);  // the scale was measured
  // The car set's warp along the points' paths, in the estimator's passes and the feedback's.
  EstimatorConfig car = slow;
  car.warp_integration_steps = 1;
  EgomotionEstimator integrated(makeAnalyticBasis(c.camera(), c.baseToCamera(), ac, "test"), car);
  EXPECT_EQ(steadyFrameAllocations(integrated, car), 0) << "30 Hz set, ground-plane start, integrated warp";
  // The counter works: a vector of a few kilobytes is one allocation.
  allocations = 0;
  counting = true;
  std::vector<float>* v = new std::vector<float>(1000);
  counting = false;
  delete v;
  EXPECT_GE(allocations.load(), 2);
}
