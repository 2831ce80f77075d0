#include "hfr_egomotion/data/sequence_io.h"
#include "reader_numbers.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <sys/stat.h>

#include <opencv2/imgcodecs.hpp>

namespace hfr_egomotion
{
namespace
{
void makeDir(const std::string& d)
{
  if (::mkdir(d.c_str(), 0755) != 0 && errno != EEXIST)
    throw SequenceError("cannot create folder '" + d + "'");
}
const char* const kFormat = "hfr_egomotion_sequence";
const char* const kCsvHeader = "index,stamp,x,y,z,qx,qy,qz,qw,vx,vy,vz,wx,wy,wz";
}  // namespace

namespace
{
// 16-bit PNG in millimetres (0 = none) to CV_32F metres.
cv::Mat readDepthMillimetres(const std::string& path)
{
  cv::Mat mm = cv::imread(path, cv::IMREAD_UNCHANGED);
  if (mm.empty() || mm.type() != CV_16U)
    throw SequenceError("cannot read 16-bit depth " + path);
  cv::Mat m;
  mm.convertTo(m, CV_32F, 1e-3);
  return m;
}

// 8-bit grey image at the camera's size (a width of 0: any size).
cv::Mat readGrey(const std::string& path, const PinholeCamera& cam)
{
  cv::Mat m = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (m.empty() || (cam.width > 0 && (m.cols != cam.width || m.rows != cam.height)))
    throw SequenceError("cannot read image " + path + " at the sequence's size");
  return m;
}

std::string sevenScenesPath(const std::string& dir, int k, const char* suffix)
{
  char name[48];
  std::snprintf(name, sizeof(name), "/frame-%06d.%s", k, suffix);
  return dir + name;
}

Eigen::Matrix4d readMatrix(const std::string& path, int rows)
{
  std::ifstream in(path);
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < (rows == 3 ? 3 : 4); ++c)
      if (!(in >> m(r, c)))
        throw SequenceError("cannot read a " + std::to_string(rows) + "-row matrix from " + path);
  return m;
}
}  // namespace

std::string framePath(const std::string& dir, const std::string& sub, int k)
{
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.png", k);
  return dir + "/" + sub + "/" + name;
}

SequenceWriter::SequenceWriter(const std::string& dir, SequenceInfo info) : dir_(dir), info_(std::move(info))
{
  makeDir(dir_);
  makeDir(dir_ + "/images");
  if (info_.has_depth)
    makeDir(dir_ + "/depth");
  info_.frames.clear();
}

void SequenceWriter::add(const SequenceFrame& f, const cv::Mat& image8, const cv::Mat& depth_m)
{
  if (f.index != static_cast<int>(info_.frames.size()))
    throw SequenceError("frames must be added in order");
  if (image8.type() != CV_8UC1 || image8.cols != info_.camera.width || image8.rows != info_.camera.height)
    throw SequenceError("image of frame " + std::to_string(f.index) + " has the wrong size or type");
  if (!cv::imwrite(framePath(dir_, "images", f.index), image8))
    throw SequenceError("cannot write " + framePath(dir_, "images", f.index));
  if (info_.has_depth)
  {
    cv::Mat mm;
    depth_m.convertTo(mm, CV_16U, 1000.0);  // saturates beyond 65.5 m
    if (!cv::imwrite(framePath(dir_, "depth", f.index), mm))
      throw SequenceError("cannot write " + framePath(dir_, "depth", f.index));
  }
  info_.frames.push_back(f);
}

void SequenceWriter::finish()
{
  if (finished_)
    return;
  finished_ = true;
  {
    cv::FileStorage fs(dir_ + "/sequence.json", cv::FileStorage::WRITE | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened())
      throw SequenceError("cannot write " + dir_ + "/sequence.json");
    const PinholeCamera& c = info_.camera;
    fs << "format" << kFormat << "version" << 1;
    fs << "frames" << static_cast<int>(info_.frames.size()) << "fps" << info_.fps;
    fs << "width" << c.width << "height" << c.height;
    fs << "intrinsics" << "{" << "fx" << c.fx << "fy" << c.fy << "cx" << c.cx << "cy" << c.cy << "}";
    fs << "T_base_camera" << "[";
    for (int r = 0; r < 4; ++r)
      for (int col = 0; col < 4; ++col)
        fs << info_.T_base_camera.matrix()(r, col);
    fs << "]";
    fs << "scene" << info_.scene << "trajectory" << info_.trajectory;
    fs << "seed" << std::to_string(info_.seed);
    fs << "noise_sigma_dn" << info_.noise_sigma_dn << "brightness_jitter" << info_.brightness_jitter;
    fs << "has_depth" << static_cast<int>(info_.has_depth);
    fs << "base_on_ground" << static_cast<int>(info_.base_on_ground);
    fs << "depth_units" << "uint16 millimetres along the optical axis, 0 = none";
    fs << "frames_columns" << kCsvHeader;
  }
  std::ofstream csv(dir_ + "/frames.csv");
  csv << kCsvHeader << "\n" << std::setprecision(17);
  for (const auto& f : info_.frames)
  {
    const Eigen::Quaterniond q(f.T_odom_base.linear());
    const Eigen::Vector3d t = f.T_odom_base.translation();
    csv << f.index << ',' << f.stamp << ',' << t.x() << ',' << t.y() << ',' << t.z() << ',' << q.x() << ',' << q.y()
        << ',' << q.z() << ',' << q.w();
    for (int i = 0; i < 6; ++i)
      csv << ',' << f.motion[i];
    csv << "\n";
  }
  if (!csv)
    throw SequenceError("cannot write " + dir_ + "/frames.csv");
}

SequenceWriter::~SequenceWriter()
{
  try
  {
    finish();
  }
  catch (...)
  {
    // Destructors must not throw; finish() is called explicitly by users who want errors.
  }
}

SequenceReader::SequenceReader(const std::string& dir) : dir_(dir)
{
  const std::string meta = dir + "/sequence.json";
  try
  {
    cv::FileStorage fs(meta, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON);
    if (!fs.isOpened())
      throw SequenceError("'" + dir + "' is not a sequence folder: cannot read " + meta);
    if (static_cast<std::string>(fs["format"]) != kFormat)
      throw SequenceError(meta + " is not a hfr_egomotion sequence description");
    PinholeCamera& c = info_.camera;
    c.width = static_cast<int>(fs["width"]);
    c.height = static_cast<int>(fs["height"]);
    const cv::FileNode in = fs["intrinsics"];
    c.fx = static_cast<double>(in["fx"]);
    c.fy = static_cast<double>(in["fy"]);
    c.cx = static_cast<double>(in["cx"]);
    c.cy = static_cast<double>(in["cy"]);
    if (!c.valid())
      throw SequenceError(meta + " has invalid image size or intrinsics");
    info_.fps = static_cast<double>(fs["fps"]);
    const cv::FileNode T = fs["T_base_camera"];
    if (!T.isSeq() || T.size() != 16)
      throw SequenceError(meta + ": T_base_camera must hold 16 numbers");
    for (int i = 0; i < 12; ++i)
      info_.T_base_camera.matrix()(i / 4, i % 4) = static_cast<double>(T[i]);
    info_.scene = static_cast<std::string>(fs["scene"]);
    info_.trajectory = static_cast<std::string>(fs["trajectory"]);
    info_.seed = std::stoull("0" + static_cast<std::string>(fs["seed"]));
    info_.noise_sigma_dn = static_cast<double>(fs["noise_sigma_dn"]);
    info_.brightness_jitter = static_cast<double>(fs["brightness_jitter"]);
    info_.has_depth = static_cast<int>(fs["has_depth"]) != 0;
    info_.base_on_ground = static_cast<int>(fs["base_on_ground"]) != 0;  // absent: unknown
  }
  catch (const cv::Exception& e)
  {
    throw SequenceError(meta + " is corrupt: " + e.msg);
  }
  std::ifstream csv(dir + "/frames.csv");
  std::string line;
  if (!csv || !std::getline(csv, line) || line != kCsvHeader)
    throw SequenceError(dir + "/frames.csv is missing or has an unexpected header");
  int lineno = 1;
  while (std::getline(csv, line))
  {
    ++lineno;
    if (line.empty())
      continue;
    std::stringstream ss(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(ss, cell, ','))
    {
      try
      {
        v.push_back(std::stod(cell));
      }
      catch (const std::exception&)
      {
        throw SequenceError(dir + "/frames.csv line " + std::to_string(lineno) + ": not a number: '" + cell + "'");
      }
    }
    if (v.size() != 15)
      throw SequenceError(dir + "/frames.csv line " + std::to_string(lineno) + ": expected 15 columns");
    SequenceFrame f;
    if (!wholeNumber(v[0], 0, INT_MAX, f.index))
      throw SequenceError(dir + "/frames.csv line " + std::to_string(lineno) + ": the frame index is not a whole number");
    f.stamp = v[1];
    f.T_odom_base.translation() = Eigen::Vector3d(v[2], v[3], v[4]);
    f.T_odom_base.linear() = Eigen::Quaterniond(v[8], v[5], v[6], v[7]).normalized().toRotationMatrix();
    for (int i = 0; i < 6; ++i)
      f.motion[i] = v[9 + static_cast<size_t>(i)];
    if (f.index != static_cast<int>(info_.frames.size()))
      throw SequenceError(dir + "/frames.csv line " + std::to_string(lineno) + ": frame indices must count from 0");
    info_.frames.push_back(f);
  }
  if (info_.frames.empty())
    throw SequenceError(dir + "/frames.csv lists no frames");
}

cv::Mat SequenceReader::image(int k) const
{
  return readGrey(framePath(dir_, "images", k), info_.camera);
}


SevenScenesReader::SevenScenesReader(const std::string& dir, double fps) : dir_(dir)
{
  if (!(fps > 0.0))
    throw SequenceError("7-Scenes sequences need --fps > 0");
  const Eigen::Matrix4d K = readMatrix(dir + "/camera-intrinsics.txt", 3);
  PinholeCamera& c = info_.camera;
  c.fx = K(0, 0);
  c.fy = K(1, 1);
  c.cx = K(0, 2);
  c.cy = K(1, 2);
  info_.fps = fps;
  info_.scene = "7scenes";
  info_.trajectory = "hand-held";
  info_.T_base_camera = cameraMount(0.0, 0.0, 0.0, 0.0);
  const Eigen::Isometry3d T_camera_base = info_.T_base_camera.inverse();
  for (int k = 0;; ++k)
  {
    const std::string pose = sevenScenesPath(dir, k, "pose.txt");
    if (!std::ifstream(pose))
      break;
    SequenceFrame f;
    f.index = k;
    f.stamp = k / fps;
    Eigen::Isometry3d T_world_camera;
    T_world_camera.matrix() = readMatrix(pose, 4);
    // Re-orthonormalise: the files hold about seven digits.
    T_world_camera.linear() = Eigen::Quaterniond(T_world_camera.linear()).normalized().toRotationMatrix();
    f.T_odom_base = T_world_camera * T_camera_base;
    if (k > 0)
      f.motion = relativeMotion(info_.frames.back().T_odom_base, f.T_odom_base);
    info_.frames.push_back(f);
  }
  if (info_.frames.empty())
    throw SequenceError("'" + dir + "' holds no 7-Scenes frames (frame-000000.pose.txt)");
  const cv::Mat first = image(0);
  c.width = first.cols;
  c.height = first.rows;
  if (!c.valid())
    throw SequenceError(dir + "/camera-intrinsics.txt holds invalid intrinsics");
  info_.has_depth = static_cast<bool>(std::ifstream(sevenScenesPath(dir, 0, "depth.png")));
}

cv::Mat SevenScenesReader::image(int k) const
{
  return readGrey(sevenScenesPath(dir_, k, "color.jpg"), info_.camera);
}

cv::Mat SevenScenesReader::depth(int k) const
{
  return readDepthMillimetres(sevenScenesPath(dir_, k, "depth.png"));
}

std::unique_ptr<FrameSource> openSequence(const std::string& dir, const std::string& format, double fps)
{
  if (format == "render")
    return std::unique_ptr<FrameSource>(new SequenceReader(dir));
  if (format == "7scenes")
    return std::unique_ptr<FrameSource>(new SevenScenesReader(dir, fps));
  if (format == "tum")
    return std::unique_ptr<FrameSource>(new TumReader(dir));
  if (format == "kitti")
    return std::unique_ptr<FrameSource>(new KittiReader(dir));
  if (format == "euroc")
    return std::unique_ptr<FrameSource>(new EurocReader(dir));
  throw SequenceError("unknown sequence format '" + format + "' (render, 7scenes, tum, kitti or euroc)");
}

cv::Mat SequenceReader::depth(int k) const
{
  if (!info_.has_depth)
    throw SequenceError("sequence '" + dir_ + "' has no depth");
  return readDepthMillimetres(framePath(dir_, "depth", k));
}

}  // namespace hfr_egomotion
