// Readers of public datasets (TUM RGB-D, KITTI odometry, EuRoC MAV) into FrameSource, and the
// helpers they share: line-by-line parsing with file-and-line errors, ground-truth
// interpolation at the image stamps, and undistortion to a pinhole camera.
#include "hfr_egomotion/data/sequence_io.h"
#include "hfr_egomotion/runtime/rectification.h"
#include "reader_numbers.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <utility>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace hfr_egomotion
{
namespace
{
std::string at(const std::string& path, int line)
{
  return path + " line " + std::to_string(line);
}

bool exists(const std::string& path)
{
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string trim(const std::string& s)
{
  const char* const space = " \t\r\n";
  const size_t a = s.find_first_not_of(space);
  if (a == std::string::npos)
    return std::string();
  return s.substr(a, s.find_last_not_of(space) - a + 1);
}

// Lines of a text file with their numbers; skips blank lines and '#' comment lines, strips '\r'.
class Lines
{
public:
  explicit Lines(const std::string& path) : path_(path), in_(path)
  {
    if (!in_)
      throw SequenceError("cannot open " + path);
  }
  bool next(std::string& line)
  {
    while (std::getline(in_, line))
    {
      ++number_;
      line = trim(line);
      if (!line.empty() && line[0] != '#')
        return true;
    }
    return false;
  }
  int number() const { return number_; }
  std::string where() const { return at(path_, number_); }

private:
  std::string path_;
  std::ifstream in_;
  int number_ = 0;
};

double toNumber(const std::string& token, const std::string& where)
{
  const std::string t = trim(token);
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(t.c_str(), &end);
  if (t.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw SequenceError(where + ": not a number: '" + t + "'");
  return v;
}

uint64_t toNanoseconds(const std::string& token, const std::string& where)
{
  const std::string t = trim(token);
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
  if (t.empty() || t[0] == '-' || *end != '\0' || errno == ERANGE)
    throw SequenceError(where + ": not a time stamp in nanoseconds: '" + t + "'");
  return v;
}

double nanosecondsToSeconds(uint64_t ns)
{
  return static_cast<double>(ns / 1000000000ull) + static_cast<double>(ns % 1000000000ull) * 1e-9;
}

std::vector<std::string> splitWhitespace(const std::string& line)
{
  std::vector<std::string> out;
  std::istringstream ss(line);
  std::string t;
  while (ss >> t)
    out.push_back(t);
  return out;
}

std::vector<std::string> splitCommas(const std::string& line)
{
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string t;
  while (std::getline(ss, t, ','))
    out.push_back(trim(t));
  if (!line.empty() && line.back() == ',')
    out.push_back(std::string());
  return out;
}

// Unit quaternion (x, y, z, w) from a file; a zero or non-finite one is an error.
Eigen::Quaterniond unitQuaternion(double w, double x, double y, double z, const std::string& where)
{
  Eigen::Quaterniond q(w, x, y, z);
  if (!(q.norm() > 1e-6))
    throw SequenceError(where + ": the quaternion has zero length");
  return q.normalized();
}

// 3×4 row-major [R | t] to an isometry, the rotation re-orthonormalised (files hold few digits).
Eigen::Isometry3d fromRowMajor3x4(const std::vector<double>& v)
{
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  for (int r = 0; r < 3; ++r)
  {
    for (int c = 0; c < 3; ++c)
      R(r, c) = v[static_cast<size_t>(4 * r + c)];
    t[r] = v[static_cast<size_t>(4 * r + 3)];
  }
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond(R).normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

std::vector<double> numbers(const std::vector<std::string>& tokens, const std::string& where)
{
  std::vector<double> v;
  v.reserve(tokens.size());
  for (const auto& t : tokens)
    v.push_back(toNumber(t, where));
  return v;
}

// 8-bit grey image at the camera's size (a width of 0: any size).
cv::Mat readGrey(const std::string& path, const PinholeCamera& cam)
{
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty())
    throw SequenceError("cannot read image " + path);
  if (cam.width > 0 && (m.cols != cam.width || m.rows != cam.height))
    throw SequenceError("image " + path + " is " + std::to_string(m.cols) + "x" + std::to_string(m.rows) +
                        ", the camera's images are " + std::to_string(cam.width) + "x" + std::to_string(cam.height));
  return m;
}

// "stamp filename" lines (TUM's rgb.txt, depth.txt).
std::vector<std::pair<double, std::string>> readStampedFiles(const std::string& path)
{
  std::vector<std::pair<double, std::string>> out;
  Lines lines(path);
  std::string line;
  while (lines.next(line))
  {
    const std::vector<std::string> t = splitWhitespace(line);
    if (t.size() != 2)
      throw SequenceError(lines.where() + ": expected \"stamp filename\", got '" + line + "'");
    out.emplace_back(toNumber(t[0], lines.where()), t[1]);
  }
  return out;
}

void sortByStamp(std::vector<StampedPose>& poses)
{
  std::stable_sort(poses.begin(), poses.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp < b.stamp; });
}

// Ground truth in EuRoC's state format: "stamp_ns, px, py, pz, qw, qx, qy, qz, …".
std::vector<StampedPose> readEurocStates(const std::string& path)
{
  std::vector<StampedPose> out;
  Lines lines(path);
  std::string line;
  while (lines.next(line))
  {
    const std::vector<std::string> c = splitCommas(line);
    if (c.size() < 8)
      throw SequenceError(lines.where() + ": expected at least 8 columns (stamp [ns], p_x, p_y, p_z, q_w, q_x, q_y, "
                                          "q_z), got " + std::to_string(c.size()));
    StampedPose p;
    p.stamp = nanosecondsToSeconds(toNanoseconds(c[0], lines.where()));
    const std::vector<double> v = numbers(std::vector<std::string>(c.begin() + 1, c.begin() + 8), lines.where());
    p.pose.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
    p.pose.linear() = unitQuaternion(v[3], v[4], v[5], v[6], lines.where()).toRotationMatrix();
    out.push_back(p);
  }
  sortByStamp(out);
  return out;
}

// Mean frame rate of the frames' stamps (0 for a single frame).
double meanRate(const std::vector<SequenceFrame>& frames)
{
  if (frames.size() < 2)
    return 0.0;
  const double span = frames.back().stamp - frames.front().stamp;
  return span > 0.0 ? static_cast<double>(frames.size() - 1) / span : 0.0;
}

// Appends the next frame; its index and its motion from the previous frame are filled in here.
void appendFrame(std::vector<SequenceFrame>& frames, double stamp, const Eigen::Isometry3d& T_odom_base)
{
  SequenceFrame f;
  f.index = static_cast<int>(frames.size());
  f.stamp = stamp;
  f.T_odom_base = T_odom_base;
  if (!frames.empty())
    f.motion = relativeMotion(frames.back().T_odom_base, f.T_odom_base);
  frames.push_back(f);
}

std::string folderName(const std::string& dir)
{
  std::error_code ec;
  std::filesystem::path p = std::filesystem::weakly_canonical(dir, ec);
  if (ec)
    p = std::filesystem::path(dir).lexically_normal();
  if (p.filename().empty())
    p = p.parent_path();
  return p.filename().string();
}

// The few keys of a EuRoC sensor.yaml, read without a YAML library: top-level "key: value" with
// indented continuation lines (T_BS's rows/cols/data, a flow list over several lines).
class SensorYaml
{
public:
  explicit SensorYaml(const std::string& path) : path_(path)
  {
    std::ifstream in(path);
    if (!in)
      throw SequenceError("cannot open " + path);
    std::string line;
    std::string key;
    for (int n = 1; std::getline(in, line); ++n)
    {
      const size_t hash = line.find('#');
      if (hash != std::string::npos)
        line.erase(hash);
      if (trim(line).empty() || line[0] == '%' || line.rfind("---", 0) == 0)
        continue;
      const bool top = line[0] != ' ' && line[0] != '\t';
      const size_t colon = line.find(':');
      if (top)
      {
        if (colon == std::string::npos)
          throw SequenceError(at(path, n) + ": expected \"key: value\"");
        key = trim(line.substr(0, colon));
        values_[key] = { n, line.substr(colon + 1) };
      }
      else if (!key.empty())
        values_[key].second += "\n" + line;
    }
  }

  bool has(const std::string& key) const { return values_.count(key) != 0; }

  std::string text(const std::string& key) const { return trim(entry(key).second); }

  // A flow list "[a, b, …]" of numbers; `expected` > 0 demands that many.
  std::vector<double> list(const std::string& key, size_t expected) const
  {
    const auto& e = entry(key);
    std::string s = e.second;
    // A matrix node: {rows, cols, data: [...]}; its numbers are the data list.
    const size_t data = s.find("data:");
    if (data != std::string::npos)
      s = s.substr(data + 5);
    const size_t open = s.find('['), close = s.find(']');
    const std::string where = at(path_, e.first) + " (" + key + ")";
    if (open == std::string::npos || close == std::string::npos || close < open)
      throw SequenceError(where + ": expected a list [a, b, ...]");
    std::vector<std::string> tokens = splitCommas(s.substr(open + 1, close - open - 1));
    if (tokens.size() == 1 && tokens[0].empty())
      tokens.clear();
    std::vector<double> v = numbers(tokens, where);
    if (expected > 0 && v.size() != expected)
      throw SequenceError(where + ": expected " + std::to_string(expected) + " numbers, got " +
                          std::to_string(v.size()));
    return v;
  }

private:
  const std::pair<int, std::string>& entry(const std::string& key) const
  {
    const auto it = values_.find(key);
    if (it == values_.end())
      throw SequenceError(path_ + " has no '" + key + "'");
    return it->second;
  }

  std::string path_;
  std::map<std::string, std::pair<int, std::string>> values_;  // key: (line, value text)
};
}  // namespace

bool interpolatePose(const std::vector<StampedPose>& samples, double t, double max_gap_s, Eigen::Isometry3d& out)
{
  const auto after = std::lower_bound(samples.begin(), samples.end(), t,
                                      [](const StampedPose& p, double s) { return p.stamp < s; });
  if (after == samples.end())
    return false;
  if (after->stamp == t)
  {
    out = after->pose;
    return true;
  }
  if (after == samples.begin())
    return false;
  const StampedPose& a = *(after - 1);
  const StampedPose& b = *after;
  if (b.stamp - a.stamp > max_gap_s)
    return false;
  const double s = (t - a.stamp) / (b.stamp - a.stamp);
  const Eigen::Quaterniond qa(a.pose.linear()), qb(b.pose.linear());
  out = Eigen::Isometry3d::Identity();
  out.linear() = qa.slerp(s, qb).normalized().toRotationMatrix();
  out.translation() = (1.0 - s) * a.pose.translation() + s * b.pose.translation();
  return true;
}

std::vector<StampedPose> readTumTrajectory(const std::string& path)
{
  std::vector<StampedPose> out;
  Lines lines(path);
  std::string line;
  while (lines.next(line))
  {
    const std::vector<std::string> t = splitWhitespace(line);
    if (t.size() != 8)
      throw SequenceError(lines.where() + ": expected 8 columns (stamp tx ty tz qx qy qz qw), got " +
                          std::to_string(t.size()));
    const std::vector<double> v = numbers(t, lines.where());
    StampedPose p;
    p.stamp = v[0] > 1e12 ? v[0] * 1e-9 : v[0];
    p.pose.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
    p.pose.linear() = unitQuaternion(v[7], v[4], v[5], v[6], lines.where()).toRotationMatrix();
    out.push_back(p);
  }
  sortByStamp(out);
  return out;
}

Undistorter::Undistorter(const PinholeCamera& cam, const std::vector<double>& coefficients)
  : coefficients_(coefficients)
{
  if (coefficients.size() != 4 && coefficients.size() != 5)
    throw SequenceError("radial-tangential distortion needs 4 or 5 coefficients (k1 k2 p1 p2 [k3]), got " +
                        std::to_string(coefficients.size()));
  if (std::all_of(coefficients.begin(), coefficients.end(), [](double c) { return c == 0.0; }))
    return;
  const cv::Matx33d K(cam.fx, 0.0, cam.cx, 0.0, cam.fy, cam.cy, 0.0, 0.0, 1.0);
  // newCameraMatrix = K: the undistorted image is the pinhole with the same intrinsics.
  undistortRectifyMap(K, coefficients, cv::Matx33d::eye(), K, cv::Size(cam.width, cam.height), map_x_, map_y_);
}

cv::Mat Undistorter::apply(const cv::Mat& distorted, bool nearest) const
{
  if (!active())
    return distorted;
  cv::Mat out;
  cv::remap(distorted, out, map_x_, map_y_, nearest ? cv::INTER_NEAREST : cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  return out;
}

// ---------------------------------------------------------------------------------------------
// TUM RGB-D

TumReader::TumReader(const std::string& dir, double max_gap_s) : dir_(dir)
{
  const std::string rgb_txt = dir + "/rgb.txt";
  if (!exists(rgb_txt))
    throw SequenceError("'" + dir + "' is not a TUM RGB-D folder: no rgb.txt");
  const auto rgb = readStampedFiles(rgb_txt);

  std::string calib;
  for (const char* name : { "/camera.txt", "/calibration.txt" })
    if (calib.empty() && exists(dir + name))
      calib = dir + name;
  if (calib.empty())
    throw SequenceError("TUM folder '" + dir +
                        "' has no camera.txt (or calibration.txt): write one line \"fx fy cx cy [k1 k2 p1 p2 k3]\" "
                        "with the colour camera's calibration, e.g. freiburg1: 517.3 516.5 318.6 255.3 0.2624 "
                        "-0.9531 -0.0054 0.0026 1.1633");
  std::vector<double> k;
  {
    Lines lines(calib);
    std::string line;
    if (!lines.next(line))
      throw SequenceError(calib + " is empty: expected \"fx fy cx cy [k1 k2 p1 p2 [k3]]\"");
    k = numbers(splitWhitespace(line), lines.where());
    if (k.size() != 4 && k.size() != 8 && k.size() != 9)
      throw SequenceError(lines.where() + ": expected \"fx fy cx cy [k1 k2 p1 p2 [k3]]\" (4, 8 or 9 numbers), got " +
                          std::to_string(k.size()));
  }
  PinholeCamera& c = info_.camera;
  c.fx = k[0];
  c.fy = k[1];
  c.cx = k[2];
  c.cy = k[3];

  const std::string gt_txt = dir + "/groundtruth.txt";
  if (!exists(gt_txt))
    throw SequenceError("TUM folder '" + dir + "' has no groundtruth.txt");
  const std::vector<StampedPose> gt = readTumTrajectory(gt_txt);

  std::vector<std::pair<double, std::string>> depth;
  const std::string depth_txt = dir + "/depth.txt";
  if (exists(depth_txt))
    depth = readStampedFiles(depth_txt);
  std::sort(depth.begin(), depth.end());
  info_.has_depth = !depth.empty();

  info_.scene = "tum";
  info_.trajectory = folderName(dir);
  info_.T_base_camera = cameraMount(0.0, 0.0, 0.0, 0.0);
  const Eigen::Isometry3d T_camera_base = info_.T_base_camera.inverse();
  for (const auto& [stamp, file] : rgb)
  {
    Eigen::Isometry3d T_world_camera;
    if (!interpolatePose(gt, stamp, max_gap_s, T_world_camera))
    {
      ++dropped_;
      continue;
    }
    appendFrame(info_.frames, stamp, T_world_camera * T_camera_base);
    images_.push_back(dir + "/" + file);
    std::string depth_file;
    if (!depth.empty())
    {
      // Nearest depth image within 0.02 s (TUM's associate.py default).
      const auto after = std::lower_bound(depth.begin(), depth.end(), std::make_pair(stamp, std::string()));
      double best = 0.02;
      for (auto it : { after, after == depth.begin() ? depth.end() : after - 1 })
        if (it != depth.end() && std::abs(it->first - stamp) <= best)
        {
          best = std::abs(it->first - stamp);
          depth_file = dir + "/" + it->second;
        }
    }
    depths_.push_back(depth_file);
  }
  if (info_.frames.empty())
    throw SequenceError("no image of " + rgb_txt + " lies within the ground truth of " + gt_txt + " (gaps up to " +
                        std::to_string(max_gap_s) + " s)");
  info_.fps = meanRate(info_.frames);
  const cv::Mat first = readGrey(images_[0], c);
  c.width = first.cols;
  c.height = first.rows;
  if (!c.valid())
    throw SequenceError(calib + " holds invalid intrinsics");
  if (k.size() > 4)
    undistort_ = Undistorter(c, std::vector<double>(k.begin() + 4, k.end()));
}

cv::Mat TumReader::image(int k) const
{
  return undistort_.apply(readGrey(images_.at(static_cast<size_t>(k)), info_.camera));
}

cv::Mat TumReader::depth(int k) const
{
  if (!info_.has_depth)
    throw SequenceError("TUM folder '" + dir_ + "' has no depth (no depth.txt)");
  const std::string& path = depths_.at(static_cast<size_t>(k));
  if (path.empty())
    return cv::Mat::zeros(info_.camera.height, info_.camera.width, CV_32F);
  const cv::Mat raw = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (raw.empty() || raw.type() != CV_16U)
    throw SequenceError("cannot read 16-bit depth " + path);
  if (raw.cols != info_.camera.width || raw.rows != info_.camera.height)
    throw SequenceError("depth " + path + " is not at the camera's size");
  cv::Mat m;
  undistort_.apply(raw, true).convertTo(m, CV_32F, 1.0 / 5000.0);
  return m;
}

// ---------------------------------------------------------------------------------------------
// KITTI odometry

KittiReader::KittiReader(const std::string& dir) : dir_(dir)
{
  const std::string calib = dir + "/calib.txt";
  if (!exists(calib))
    throw SequenceError("'" + dir + "' is not a KITTI odometry sequence folder: no calib.txt");
  std::vector<double> P;
  {
    Lines lines(calib);
    std::string line;
    while (P.empty() && lines.next(line))
      if (line.rfind("P0:", 0) == 0)
      {
        P = numbers(splitWhitespace(line.substr(3)), lines.where());
        if (P.size() != 12)
          throw SequenceError(lines.where() + ": P0 needs 12 numbers, got " + std::to_string(P.size()));
      }
    if (P.empty())
      throw SequenceError(calib + " has no line \"P0: 12 numbers\"");
  }
  PinholeCamera& c = info_.camera;
  c.fx = P[0];
  c.cx = P[2];
  c.fy = P[5];
  c.cy = P[6];

  std::vector<double> stamps;
  const std::string times = dir + "/times.txt";
  {
    Lines lines(times);
    std::string line;
    while (lines.next(line))
      stamps.push_back(toNumber(line, lines.where()));
  }

  const std::string local = dir + "/poses.txt";
  const std::string name = folderName(dir);
  const std::string shared = dir + "/../../poses/" + name + ".txt";
  const std::string poses = exists(local) ? local : shared;
  if (!exists(poses))
    throw SequenceError("KITTI sequence '" + dir + "' has no ground truth: neither " + local + " nor " + shared);
  std::vector<Eigen::Isometry3d> T_world_camera;
  {
    Lines lines(poses);
    std::string line;
    while (lines.next(line))
    {
      const std::vector<double> v = numbers(splitWhitespace(line), lines.where());
      if (v.size() != 12)
        throw SequenceError(lines.where() + ": expected 12 numbers (3x4 camera-to-world), got " +
                            std::to_string(v.size()));
      T_world_camera.push_back(fromRowMajor3x4(v));
    }
  }
  if (T_world_camera.size() != stamps.size())
    throw SequenceError(poses + " holds " + std::to_string(T_world_camera.size()) + " poses, " + times + " " +
                        std::to_string(stamps.size()) + " stamps");
  if (stamps.empty())
    throw SequenceError(times + " lists no frames");

  info_.scene = "kitti";
  info_.trajectory = name;
  info_.T_base_camera = cameraMount(0.0, 0.0, 0.0, 0.0);
  const Eigen::Isometry3d T_camera_base = info_.T_base_camera.inverse();
  for (size_t i = 0; i < stamps.size(); ++i)
    appendFrame(info_.frames, stamps[i], T_world_camera[i] * T_camera_base);
  info_.fps = meanRate(info_.frames);
  const cv::Mat first = image(0);
  c.width = first.cols;
  c.height = first.rows;
  if (!c.valid())
    throw SequenceError(calib + ": P0 holds invalid intrinsics");
}

cv::Mat KittiReader::image(int k) const
{
  return readGrey(framePath(dir_, "image_0", k), info_.camera);
}

cv::Mat KittiReader::depth(int) const
{
  throw SequenceError("KITTI sequence '" + dir_ + "' has no depth");
}

// ---------------------------------------------------------------------------------------------
// EuRoC MAV

EurocReader::EurocReader(const std::string& dir, const std::string& ground_truth, double max_gap_s)
{
  if (exists(dir + "/mav0/cam0/data.csv"))
    mav0_ = dir + "/mav0";
  else if (exists(dir + "/cam0/data.csv"))
    mav0_ = dir;
  else
    throw SequenceError("'" + dir + "' is not a EuRoC folder: no mav0/cam0/data.csv");

  const std::string yaml_path = mav0_ + "/cam0/sensor.yaml";
  const SensorYaml yaml(yaml_path);
  const std::vector<double> T = yaml.list("T_BS", 16);
  const std::vector<double> res = yaml.list("resolution", 2);
  const std::vector<double> in = yaml.list("intrinsics", 4);
  if (yaml.has("camera_model") && yaml.text("camera_model") != "pinhole")
    throw SequenceError(yaml_path + ": camera_model '" + yaml.text("camera_model") + "' is not supported (pinhole)");
  std::vector<double> distortion(4, 0.0);
  if (yaml.has("distortion_coefficients"))
  {
    const std::string model = yaml.has("distortion_model") ? yaml.text("distortion_model") : "radial-tangential";
    if (model != "radial-tangential")
      throw SequenceError(yaml_path + ": distortion_model '" + model + "' is not supported (radial-tangential)");
    distortion = yaml.list("distortion_coefficients", 0);
    if (distortion.size() != 4 && distortion.size() != 5)
      throw SequenceError(yaml_path + ": distortion_coefficients needs 4 numbers (k1, k2, p1, p2)");
  }
  PinholeCamera& c = info_.camera;
  const bool whole = wholeNumber(res[0], 1, INT_MAX, c.width) && wholeNumber(res[1], 1, INT_MAX, c.height);
  c.fx = in[0];
  c.fy = in[1];
  c.cx = in[2];
  c.cy = in[3];
  if (!whole || !c.valid())
    throw SequenceError(yaml_path + " holds an invalid resolution or intrinsics");
  info_.T_base_camera = fromRowMajor3x4(T);

  std::string gt_path = ground_truth;
  if (gt_path.empty())
    for (const std::string& p : { mav0_ + "/state_groundtruth_estimate0/data.csv", dir + "/groundtruth.txt",
                                  mav0_ + "/groundtruth.txt" })
      if (gt_path.empty() && exists(p))
        gt_path = p;
  if (gt_path.empty())
    throw SequenceError("EuRoC folder '" + dir + "' has no ground truth (" + mav0_ +
                        "/state_groundtruth_estimate0/data.csv or groundtruth.txt)");
  if (!exists(gt_path))
    throw SequenceError("no ground-truth file " + gt_path);
  const bool csv = gt_path.size() >= 4 && gt_path.compare(gt_path.size() - 4, 4, ".csv") == 0;
  const std::vector<StampedPose> gt = csv ? readEurocStates(gt_path) : readTumTrajectory(gt_path);

  const std::string list = mav0_ + "/cam0/data.csv";
  Lines lines(list);
  std::string line;
  while (lines.next(line))
  {
    const std::vector<std::string> cells = splitCommas(line);
    if (cells.size() != 2 || cells[1].empty())
      throw SequenceError(lines.where() + ": expected \"timestamp [ns],filename\", got '" + line + "'");
    const double stamp = nanosecondsToSeconds(toNanoseconds(cells[0], lines.where()));
    Eigen::Isometry3d T_world_body;
    if (!interpolatePose(gt, stamp, max_gap_s, T_world_body))
    {
      ++dropped_;
      continue;
    }
    appendFrame(info_.frames, stamp, T_world_body);
    images_.push_back(mav0_ + "/cam0/data/" + cells[1]);
  }
  if (info_.frames.empty())
    throw SequenceError("no image of " + list + " lies within the ground truth of " + gt_path + " (gaps up to " +
                        std::to_string(max_gap_s) + " s)");
  info_.fps = meanRate(info_.frames);
  info_.scene = "euroc";
  info_.trajectory = folderName(mav0_ == dir ? dir + "/.." : dir);
  undistort_ = Undistorter(c, distortion);
  readGrey(images_[0], c);  // fail here, not mid-sequence, on a missing data/ folder
}

cv::Mat EurocReader::image(int k) const
{
  return undistort_.apply(readGrey(images_.at(static_cast<size_t>(k)), info_.camera));
}

cv::Mat EurocReader::depth(int) const
{
  throw SequenceError("EuRoC sequence '" + mav0_ + "' has no depth");
}

}  // namespace hfr_egomotion
