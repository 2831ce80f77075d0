#include <pluginlib/class_list_macros.hpp>

#include "egomotion_ros.h"
#include "glue_nodelet.h"

namespace hfr_egomotion
{
/// Gradients to twist, odometry, tf and path. Threading: single-threaded callback queue.
class EgomotionNodelet : public GlueNodelet<EgomotionRos>
{
public:
  EgomotionNodelet() : GlueNodelet("EgomotionNodelet") {}
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::EgomotionNodelet, nodelet::Nodelet)
