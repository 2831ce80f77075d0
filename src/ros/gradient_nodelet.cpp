#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "gradient_ros.h"

namespace hfr_egomotion
{
/// Camera image to spatio-temporal gradients. Threading: single-threaded callback queue.
class GradientNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    try
    {
      impl_.reset(new GradientRos(getNodeHandle(), getPrivateNodeHandle()));
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL_STREAM("GradientNodelet not started: " << e.what());
    }
  }
  std::unique_ptr<GradientRos> impl_;
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::GradientNodelet, nodelet::Nodelet)
