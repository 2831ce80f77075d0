// The nodelet shell around a stage's ROS glue class: the glue is built in onInit from the
// nodelet's handles; a constructor that throws (a bad parameter) stops the nodelet with a fatal
// message naming it instead of taking the manager down.
#pragma once

#include <exception>
#include <memory>

#include <nodelet/nodelet.h>

namespace hfr_egomotion
{
/// `Glue` is constructed from (node handle, private node handle). Threading: the nodelet's
/// single-threaded callback queue.
template <class Glue>
class GlueNodelet : public nodelet::Nodelet
{
protected:
  explicit GlueNodelet(const char* name) : name_(name) {}

private:
  void onInit() override
  {
    try
    {
      glue_.reset(new Glue(getNodeHandle(), getPrivateNodeHandle()));
    }
    catch (const std::exception& e)
    {
      NODELET_FATAL_STREAM(name_ << " not started: " << e.what());
    }
  }
  const char* name_;
  std::unique_ptr<Glue> glue_;
};
}  // namespace hfr_egomotion
