// The nodelet shell around a stage's ROS glue class: the glue is built in onInit from the
// nodelet's handles. A constructor that throws (a bad parameter) gives a fatal message naming it,
// then onInit throws on: the nodelet loader catches that ("Failed to initialize nodelet"), so
// the load fails (`nodelet load` exits non-zero, roslaunch's required and respawn act; a
// standalone node exits 1) and the manager's process keeps running. The one exception to the
// package's no-throw convention.
#pragma once

#include <exception>
#include <memory>
#include <stdexcept>
#include <string>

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
      throw std::runtime_error(std::string(name_) + " not started: " + e.what());
    }
  }
  const char* name_;
  std::unique_ptr<Glue> glue_;
};
}  // namespace hfr_egomotion
