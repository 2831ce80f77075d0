#include <pluginlib/class_list_macros.hpp>

#include "glue_nodelet.h"
#include "gradient_ros.h"

namespace hfr_egomotion
{
/// Camera image to spatio-temporal gradients. Threading: single-threaded callback queue.
class GradientNodelet : public GlueNodelet<GradientRos>
{
public:
  GradientNodelet() : GlueNodelet("GradientNodelet") {}
};
}  // namespace hfr_egomotion

PLUGINLIB_EXPORT_CLASS(hfr_egomotion::GradientNodelet, nodelet::Nodelet)
