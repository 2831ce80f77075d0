#include <memory>

#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>

#include "egomotion_ros.h"

namespace hfr_egomotion
{
/// Gradients to twist, odometry, tf and path. Threading: single-threaded callback queue.
class EgomotionNodelet : public nodelet::Nodelet
{
  void onInit() override
  {
    try
    {
      impl_.reset(new EgomotionRos(getNodeHandle(), getPrivateNodeHandle()));
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL_STREAM("EgomotionNodelet not started: " << e.what());
    }
  }
  std::unique_ptr<EgomotionRos> impl_;
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::EgomotionNodelet, nodelet::Nodelet)
