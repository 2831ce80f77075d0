// egomotion_dds: the estimator as a native DDS node, with no ROS 1 master and no roscpp: ROS 2
// camera topics in (rt/<camera>/image_raw and rt/<camera>/camera_info, sensor_msgs Image and
// CameraInfo paired by exact stamp), the twist, odometry and tf out (rt/egomotion/
// twist_with_covariance, rt/egomotion/odom, rt/tf), through the same runtime and per-frame
// pipeline as the nodelets and run_sequence (EgomotionPipeline), the same input validation
// (checkCameraInput), and the package's loopback-only participant (participant.h).
//
// Threading: Fast DDS's listener threads only pair an image with its camera_info and queue the
// pair (sample_queue.h; a full queue drops the frame and counts it); one thread estimates.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <iostream>
#include <map>
#include <mutex>
#include <thread>

#include <sys/resource.h>

#include <opencv2/core.hpp>

#include "dds_cli.h"
#include "hfr_egomotion/dds/camera_description.h"
#include "hfr_egomotion/dds/endpoints.h"
#include "hfr_egomotion/dds/frontend_config.h"
#include "hfr_egomotion/dds/sample_queue.h"
#include "hfr_egomotion/runtime/camera_input.h"
#include "hfr_egomotion/runtime/analytic_basis.h"
#include "hfr_egomotion/runtime/estimator.h"
#include "hfr_egomotion/runtime/geometry.h"
#include "hfr_egomotion/runtime/pipeline.h"
#include "ros2_geometry_msgsPubSubTypes.h"
#include "ros2_nav_msgsPubSubTypes.h"
#include "ros2_sensor_msgsPubSubTypes.h"
#include "ros2_tf2_msgsPubSubTypes.h"

using namespace hfr_egomotion;

namespace
{
const char* const kUsage = R"(usage: egomotion_dds [--params FILE] [--basis FILE] [--config ESTIMATOR_YAML]
                     [--frames N] [--timeout S] [DDS options]
The egomotion estimator on DDS, without ROS 1: reads rt/[NS/]CAMERA/image_raw and
rt/[NS/]CAMERA/camera_info (ROS 2 sensor_msgs; CAMERA from the parameters, default camera),
writes rt/[NS/]egomotion/twist_with_covariance, rt/[NS/]egomotion/odom and rt/[NS/]tf.
  --params FILE      front end parameters (config/egomotion_dds.yaml: the estimator's keys, the
                     time rules, basis_file or the analytic basis's keys, camera_mount, frames
                     and camera; each checked against the parameter table). Without basis_file
                     the analytic basis is built from the first camera_info, the camera mounted
                     as camera_mount says or, without it, as rt/tf_static says (base_frame to
                     the image's frame)
  --basis FILE       basis flow file (make_basis or learn_basis; it carries the camera's mount);
                     overrides the file's basis_file
  --config FILE      an estimator file (config/estimator_*.yaml) instead of the file's estimator keys
  --frames N         stop after N images (default: run until --timeout or SIGINT)
  --timeout S        stop after S seconds without an image once one came (default: never)
Prints one line per second and a summary: frames, estimated, dropped by reason, CPU time.
)";

std::atomic<bool> g_stop{ false };

using Image = sensor_msgs::msg::Image;
using Info = sensor_msgs::msg::CameraInfo;

struct Frame
{
  Image image;
  Info info;
};

double stampOf(const std_msgs::msg::Header& h)
{
  return static_cast<double>(h.stamp().sec()) + 1e-9 * h.stamp().nanosec();
}

void setStamp(std_msgs::msg::Header& h, const std_msgs::msg::Header& from, const std::string& frame)
{
  h.stamp(from.stamp());
  h.frame_id().assign(frame);
}

void setVector(geometry_msgs::msg::Vector3& out, double x, double y, double z)
{
  out.x(x);
  out.y(y);
  out.z(z);
}
}  // namespace

int main(int argc, char** argv)
{
  try
  {
    const cli::Args args(argc, argv,
                         cli::withDdsOptions({ "params", "basis", "config", "frames", "timeout" }), {});
    if (args.help() || !(args.has("basis") || args.has("params")))
    {
      std::cout << kUsage << cli::kDdsUsage;
      return args.help() ? 0 : 2;
    }
    std::signal(SIGINT, [](int) { g_stop = true; });
    std::signal(SIGTERM, [](int) { g_stop = true; });
    FrontendConfig fc = args.has("params") ? loadFrontendConfig(args.str("params")) : FrontendConfig();
    if (args.has("basis"))
      fc.basis_file = args.str("basis");
    if (args.has("config"))
      fc.estimator = loadEstimatorConfig(args.str("config"));
    EgomotionPipeline pipeline(fc.estimator, fc.pipeline);
    if (!fc.basis_file.empty())
      pipeline.setBasis(BasisFlowField::load(fc.basis_file));
    const std::string base_frame = fc.base_frame, odom_frame = fc.odom_frame;
    const int max_frames = args.integer("frames", 0);
    const double timeout = args.num("timeout", 0.0);

    const DdsConfig c = cli::ddsConfigFromArgs(args);
    auto participant = createParticipant(c, "hfr_egomotion_egomotion_dds");
    const std::string camera = fc.camera;
    DdsTopicQos in_qos;
    in_qos.history_depth = 0;  // keep all: a camera at 120 Hz and up, nothing lost in the reader
    DdsTopicQos out_qos, tf_qos;
    tf_qos.history_depth = 100;

    // Pairing by exact stamp: the latest camera_infos, and images waiting for theirs.
    std::mutex pair_mutex;
    std::map<std::pair<int32_t, uint32_t>, Info> infos;
    std::deque<Image> waiting;
    SampleQueue<Frame> frames(8);
    std::atomic<uint64_t> received{ 0 }, unpaired{ 0 };
    auto key = [](const std_msgs::msg::Header& h) { return std::make_pair(h.stamp().sec(), h.stamp().nanosec()); };
    auto dispatch = [&]() {  // under pair_mutex: queue every waiting image whose camera_info came
      while (!waiting.empty())
      {
        const auto it = infos.find(key(waiting.front().header()));
        if (it == infos.end())
          break;
        frames.push([&](Frame& f) {
          f.image = std::move(waiting.front());
          f.info = it->second;
        });
        waiting.pop_front();
      }
      while (infos.size() > 16)
        infos.erase(infos.begin());
      while (waiting.size() > 16)  // their camera_infos never came
      {
        waiting.pop_front();
        ++unpaired;
      }
    };
    // The camera's mount from rt/tf_static (reliable, transient local: a late joiner gets it).
    std::mutex tf_mutex;
    std::map<std::string, Eigen::Isometry3d> mounts;  // image frame -> T_base_camera
    DdsTopicQos static_qos;
    static_qos.history_depth = 1;
    static_qos.transient_local = true;
    DdsReader<tf2_msgs::msg::TFMessagePubSubType, tf2_msgs::msg::TFMessage> static_reader(
        participant, c.topic("tf_static"), static_qos, [&](const tf2_msgs::msg::TFMessage& m) {
          std::lock_guard<std::mutex> l(tf_mutex);
          for (const auto& t : m.transforms())
            if (t.header().frame_id() == base_frame)
            {
              const auto& r = t.transform().rotation();
              const auto& p = t.transform().translation();
              Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
              T.linear() = Eigen::Quaterniond(r.w(), r.x(), r.y(), r.z()).normalized().toRotationMatrix();
              T.translation() = Eigen::Vector3d(p.x(), p.y(), p.z());
              mounts[t.child_frame_id()] = T;
            }
        });
    DdsReader<sensor_msgs::msg::CameraInfoPubSubType, Info> info_reader(
        participant, c.topic(camera + "/camera_info"), in_qos, [&](const Info& i) {
          std::lock_guard<std::mutex> l(pair_mutex);
          infos[key(i.header())] = i;
          dispatch();
        });
    DdsReader<sensor_msgs::msg::ImagePubSubType, Image> image_reader(
        participant, c.topic(camera + "/image_raw"), in_qos, [&](const Image& i) {
          ++received;
          std::lock_guard<std::mutex> l(pair_mutex);
          waiting.push_back(i);
          dispatch();
        });
    using TwistT = geometry_msgs::msg::TwistWithCovarianceStamped;
    DdsWriter<geometry_msgs::msg::TwistWithCovarianceStampedPubSubType, TwistT> twist_writer(
        participant, c.topic("egomotion/twist_with_covariance"), out_qos);
    DdsWriter<nav_msgs::msg::OdometryPubSubType, nav_msgs::msg::Odometry> odom_writer(
        participant, c.topic("egomotion/odom"), out_qos);
    DdsWriter<tf2_msgs::msg::TFMessagePubSubType, tf2_msgs::msg::TFMessage> tf_writer(participant, c.topic("tf"),
                                                                                      tf_qos);

    std::map<std::string, uint64_t> dropped;
    uint64_t processed = 0, estimated = 0;
    bool have_origin = false;
    std_msgs::msg::Header origin;
    TwistT twist;
    nav_msgs::msg::Odometry odom;
    tf2_msgs::msg::TFMessage tf;
    tf.transforms().resize(1);
    FramePyramid pyramid;
    cv::Mat gray;
    auto last_image = std::chrono::steady_clock::now();
    std::vector<double> frame_ms;  // conversion, pyramid, estimate and writes of each estimated frame
    frame_ms.reserve(1 << 16);
    std::thread worker([&] {
      while (frames.pop([&](Frame& f) {
        const auto t0 = std::chrono::steady_clock::now();
        ++processed;
        last_image = std::chrono::steady_clock::now();
        const Image& im = f.image;
        const Info& in = f.info;
        const ImageDescription d = describeImage(im);
        const IntrinsicsDescription k = describeIntrinsics(in);
        PixelEncoding enc;
        std::string kind;
        const std::string why = checkCameraInput(d, k, enc, &kind);
        if (!why.empty())
        {
          if (dropped["invalid input: " + kind]++ == 0)
            std::fprintf(stderr, "egomotion_dds: dropped a frame: %s\n", why.c_str());
          return;
        }
        if (!pipeline.ready())
        {
          // The analytic basis, from this camera_info and the mount (the parameters', or tf_static's).
          PinholeCamera cam;
          cam.width = static_cast<int>(in.width());
          cam.height = static_cast<int>(in.height());
          cam.fx = in.k()[0];
          cam.fy = in.k()[4];
          cam.cx = in.k()[2];
          cam.cy = in.k()[5];
          Eigen::Isometry3d T_bc;
          if (fc.have_mount)
            T_bc = cameraMount(fc.camera_mount[0], fc.camera_mount[1], fc.camera_mount[2],
                               fc.camera_mount[3] * M_PI / 180.0);
          else
          {
            std::lock_guard<std::mutex> l(tf_mutex);
            const auto it = mounts.find(im.header().frame_id());
            if (it == mounts.end())
            {
              if (dropped["no base-to-camera transform"]++ == 0)
                std::fprintf(stderr, "egomotion_dds: dropped a frame: no camera_mount parameter and no %s -> %s on %s\n",
                             base_frame.c_str(), im.header().frame_id().c_str(), c.topic("tf_static").c_str());
              return;
            }
            T_bc = it->second;
          }
          pipeline.setBasis(makeAnalyticBasis(cam, T_bc, fc.analytic, "egomotion_dds parameters"));
          std::fprintf(stderr, "egomotion_dds: basis ready: %s\n", pipeline.estimator()->basis().provenance.c_str());
        }
        const PinholeCamera& bc = pipeline.estimator()->basis().camera();
        if (static_cast<int>(im.width()) != bc.width || static_cast<int>(im.height()) != bc.height)
        {
          if (dropped["not the basis's camera"]++ == 0)
            std::fprintf(stderr, "egomotion_dds: dropped a frame: %ux%u, the basis is for %dx%d\n", im.width(),
                         im.height(), bc.width, bc.height);
          return;
        }
        const cv::Mat pixels(static_cast<int>(im.height()), static_cast<int>(im.width()), encodingCvType(enc),
                             const_cast<uint8_t*>(im.data().data()), im.step());
        // An 8-bit grey frame goes in as it is, as run_sequence's PNGs do; others through the
        // runtime's conversion.
        const cv::Mat* frame = &pixels;
        if (enc != PixelEncoding::Mono8)
        {
          if (!toGrayFloat(pixels, enc, gray, d.big_endian))
          {
            ++dropped["invalid input: pixel layout"];
            return;
          }
          frame = &gray;
        }
        if (!have_origin)
          origin = im.header();
        have_origin = true;
        const double stamp = stampOf(im.header()) - stampOf(origin);
        buildSchedulePyramid(pipeline.estimatorConfig(), *frame, pyramid);
        const PipelineResult r = pipeline.process(stamp, pyramid);
        if (r.outcome != FrameOutcome::Estimated)
        {
          if (r.outcome == FrameOutcome::Duplicate || r.outcome == FrameOutcome::Merged)
            ++dropped[frameOutcomeName(r.outcome)];
          return;
        }
        ++estimated;
        const Vector6d& v = r.velocity;
        setStamp(twist.header(), im.header(), base_frame);
        setVector(twist.twist().twist().linear(), v[0], v[1], v[2]);
        setVector(twist.twist().twist().angular(), v[3], v[4], v[5]);
        const Eigen::Isometry3d& pose = pipeline.pose();
        const Matrix6d& pose_cov = pipeline.poseCovariance();
        setStamp(odom.header(), im.header(), odom_frame);
        odom.child_frame_id().assign(base_frame);
        odom.twist().twist() = twist.twist().twist();
        for (int i = 0; i < 36; ++i)
        {
          twist.twist().covariance()[static_cast<size_t>(i)] = r.velocity_covariance(i / 6, i % 6);
          odom.twist().covariance()[static_cast<size_t>(i)] = r.velocity_covariance(i / 6, i % 6);
          odom.pose().covariance()[static_cast<size_t>(i)] = pose_cov(i / 6, i % 6) + (i % 7 == 0 ? 1e-9 : 0.0);
        }
        const Eigen::Vector3d t = pose.translation();
        const Eigen::Quaterniond q(pose.linear());
        odom.pose().pose().position().x(t.x());
        odom.pose().pose().position().y(t.y());
        odom.pose().pose().position().z(t.z());
        odom.pose().pose().orientation().x(q.x());
        odom.pose().pose().orientation().y(q.y());
        odom.pose().pose().orientation().z(q.z());
        odom.pose().pose().orientation().w(q.w());
        auto& ts = tf.transforms()[0];
        setStamp(ts.header(), im.header(), odom_frame);
        ts.child_frame_id().assign(base_frame);
        setVector(ts.transform().translation(), t.x(), t.y(), t.z());
        ts.transform().rotation() = odom.pose().pose().orientation();
        twist_writer.write(twist);
        odom_writer.write(odom);
        tf_writer.write(tf);
        if (frame_ms.size() < frame_ms.capacity())
          frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
      }))
      {
      }
    });
    std::fprintf(stderr, "egomotion_dds: domain %d, reading %s, writing %s; basis %s\n", c.domain_id,
                 c.topic(camera + "/image_raw").c_str(), c.topic("egomotion/odom").c_str(),
                 pipeline.ready() ? pipeline.estimator()->basis().provenance.c_str()
                                  : "analytic, from the first camera_info");
    auto next_report = std::chrono::steady_clock::now() + std::chrono::seconds(1);
    while (!g_stop)
    {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (max_frames > 0 && received.load() >= static_cast<uint64_t>(max_frames) && frames.size() == 0)
        break;
      const auto now = std::chrono::steady_clock::now();
      if (timeout > 0 && received.load() > 0 && now - last_image > std::chrono::duration<double>(timeout))
        break;
      if (now > next_report)
      {
        next_report = now + std::chrono::seconds(1);
        std::fprintf(stderr, "egomotion_dds: %lu images, %lu estimated\n", static_cast<unsigned long>(received.load()),
                     static_cast<unsigned long>(estimated));
      }
    }
    // Let the last frames out, then stop.
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    while (frames.size() > 0 && std::chrono::steady_clock::now() < end)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    frames.stop();
    worker.join();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the reliable writers' last samples
    rusage use{};
    getrusage(RUSAGE_SELF, &use);  // every thread: DDS receive and send, pairing, estimation
    const double cpu_s = static_cast<double>(use.ru_utime.tv_sec + use.ru_stime.tv_sec) +
                         1e-6 * static_cast<double>(use.ru_utime.tv_usec + use.ru_stime.tv_usec);
    std::sort(frame_ms.begin(), frame_ms.end());
    std::printf("egomotion_dds: images %lu, processed %lu, estimated %lu, queue drops %lu, no camera_info %lu, "
                "cpu_s %.3f, frame_ms_median %.3f",
                static_cast<unsigned long>(received.load()), static_cast<unsigned long>(processed),
                static_cast<unsigned long>(estimated), static_cast<unsigned long>(frames.dropped()),
                static_cast<unsigned long>(unpaired.load()), cpu_s,
                frame_ms.empty() ? 0.0 : frame_ms[frame_ms.size() / 2]);
    for (const auto& d : dropped)
      std::printf(", %s %lu", d.first.c_str(), static_cast<unsigned long>(d.second));
    std::printf("\n");
    return 0;
  }
  catch (const std::exception& e)
  {
    std::cerr << "egomotion_dds: " << e.what() << "\n";
    return 2;
  }
}
