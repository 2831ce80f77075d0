#include "hfr_egomotion/runtime/basis_flow.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/core.hpp>

namespace hfr_egomotion
{
namespace
{
const char* const kDofNames[6] = { "vx", "vy", "vz", "wx", "wy", "wz" };
const char* const kFormat = "hfr_egomotion_basis";
const int kVersion = 1;
}  // namespace

std::string dofName(Dof d)
{
  return kDofNames[static_cast<int>(d)];
}

Dof dofFromName(const std::string& name)
{
  for (int i = 0; i < 6; ++i)
  {
    if (name == kDofNames[i])
    {
      return static_cast<Dof>(i);
    }
  }
  throw std::invalid_argument("unknown degree of freedom '" + name + "' (expected vx, vy, vz, wx, wy or wz)");
}

bool isTranslation(Dof d)
{
  return static_cast<int>(d) < 3;
}

std::vector<Dof> pioneerDofs()
{
  return { Dof::Vx, Dof::Wy, Dof::Wz };
}

std::vector<Dof> groundVehicleDofs()
{
  return { Dof::Vx, Dof::Vz, Dof::Wx, Dof::Wy, Dof::Wz };
}

std::vector<Dof> allDofs()
{
  return { Dof::Vx, Dof::Vy, Dof::Vz, Dof::Wx, Dof::Wy, Dof::Wz };
}

std::vector<Dof> parseDofs(const std::string& spec)
{
  if (spec == "pioneer")
  {
    return pioneerDofs();
  }
  if (spec == "ground_vehicle")
  {
    return groundVehicleDofs();
  }
  if (spec == "6dof" || spec == "all")
  {
    return allDofs();
  }
  std::vector<Dof> out;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ','))
  {
    const Dof d = dofFromName(item);
    if (std::find(out.begin(), out.end(), d) != out.end())
    {
      throw std::invalid_argument("degree of freedom '" + item + "' listed twice");
    }
    out.push_back(d);
  }
  if (out.empty())
  {
    throw std::invalid_argument("no degrees of freedom in '" + spec + "'");
  }
  std::sort(out.begin(), out.end());
  return out;
}

Vector6d embedDofs(const VectorK& y, const std::vector<Dof>& dofs)
{
  Vector6d y6 = Vector6d::Zero();
  for (size_t d = 0; d < dofs.size(); ++d)
    y6[static_cast<int>(dofs[d])] = y[static_cast<int>(d)];
  return y6;
}

Eigen::Isometry3d cameraMotion(const VectorK& y, const std::vector<Dof>& dofs, const Eigen::Isometry3d& T_base_camera)
{
  return T_base_camera.inverse() * expSE3(embedDofs(y, dofs)) * T_base_camera;
}

CovarianceModel CovarianceModel::defaults(int k)
{
  CovarianceModel m;
  m.hessian_scale = Eigen::VectorXd::Constant(k, 9.0);
  m.motion_coeff = Eigen::MatrixXd::Identity(k, k) * (0.05 * 0.05);
  m.floor = Eigen::VectorXd::Constant(k, 1e-10);
  m.source = "default";
  return m;
}

MatrixK CovarianceModel::covariance(const MatrixK& info, const VectorK& y) const
{
  const int k = static_cast<int>(y.size());
  const MatrixK P = info.ldlt().solve(MatrixK::Identity(k, k));
  MatrixK C(k, k);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      C(i, j) = std::sqrt(hessian_scale[i] * hessian_scale[j]) * 0.5 * (P(i, j) + P(j, i));
  for (int i = 0; i < k; ++i)
  {
    double basis = floor[i];
    for (int j = 0; j < k; ++j)
      basis += motion_coeff(i, j) * y[j] * y[j];
    C(i, i) += basis;
  }
  return C;
}

BasisFlowField::BasisFlowField(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                               std::vector<Dof> dofs, int grid_cols, int grid_rows)
  : camera_(camera), T_base_camera_(T_base_camera), dofs_(std::move(dofs)), cols_(grid_cols), rows_(grid_rows)
{
  if (!camera.valid() || grid_cols < 2 || grid_rows < 2 || dofs_.empty() || dofs_.size() > 6)
  {
    throw std::invalid_argument("basis flow field needs valid intrinsics, a grid of at least 2×2 and 1–6 DOF");
  }
  step_x_ = (camera.width - 1.0) / (cols_ - 1);
  step_y_ = (camera.height - 1.0) / (rows_ - 1);
  data_.assign(static_cast<size_t>(cols_) * rows_ * 2 * dofs_.size(), 0.0f);
  covariance_model = CovarianceModel::defaults(numDofs());
}

Eigen::Map<Eigen::Matrix<float, 2, Eigen::Dynamic>> BasisFlowField::node(int i, int j)
{
  const int k = numDofs();
  return Eigen::Map<Eigen::Matrix<float, 2, Eigen::Dynamic>>(&data_[(static_cast<size_t>(j) * cols_ + i) * 2 * k], 2, k);
}

Eigen::Map<const Eigen::Matrix<float, 2, Eigen::Dynamic>> BasisFlowField::node(int i, int j) const
{
  const int k = numDofs();
  return Eigen::Map<const Eigen::Matrix<float, 2, Eigen::Dynamic>>(&data_[(static_cast<size_t>(j) * cols_ + i) * 2 * k], 2, k);
}

BasisFlowField::Cell BasisFlowField::cell(double x, double y) const
{
  const GridCoordinate cx = gridCoordinate(x, step_x_, cols_), cy = gridCoordinate(y, step_y_, rows_);
  const float a = static_cast<float>(cx.frac);
  const float b = static_cast<float>(cy.frac);
  return Cell{ static_cast<size_t>(cy.cell) * cols_ + cx.cell, (1 - a) * (1 - b), a * (1 - b), (1 - a) * b, a * b };
}

void BasisFlowField::sample(double x, double y, float* out) const
{
  const int k2 = 2 * numDofs();
  const Cell q = cell(x, y);
  const float* p00 = &data_[q.node * k2];
  const float* p10 = p00 + k2;
  const float* p01 = p00 + static_cast<size_t>(cols_) * k2;
  const float* p11 = p01 + k2;
  for (int c = 0; c < k2; ++c)
  {
    out[c] = q.w00 * p00[c] + q.w10 * p10[c] + q.w01 * p01[c] + q.w11 * p11[c];
  }
}

void BasisFlowField::sampleLevel(int level, std::vector<float>& out, int& w, int& h) const
{
  const int k2 = 2 * numDofs();
  w = camera_.width >> level;
  h = camera_.height >> level;
  const double s = std::ldexp(1.0, level);
  const float inv_s = static_cast<float>(1.0 / s);
  out.resize(static_cast<size_t>(w) * h * k2);
  for (int r = 0; r < h; ++r)
  {
    for (int c = 0; c < w; ++c)
    {
      float* o = &out[(static_cast<size_t>(r) * w + c) * k2];
      sample((c + 0.5) * s - 0.5, (r + 0.5) * s - 0.5, o);
      for (int q = 0; q < k2; ++q)
      {
        o[q] *= inv_s;
      }
    }
  }
}

float BasisFlowField::sampleRelVar(double x, double y) const
{
  if (translation_rel_var.empty())
    return 0.0f;
  const Cell q = cell(x, y);
  const float* p = &translation_rel_var[q.node];
  return q.w00 * p[0] + q.w10 * p[1] + q.w01 * p[cols_] + q.w11 * p[cols_ + 1];
}

Eigen::Vector2d BasisFlowField::flow(double x, double y, const Eigen::VectorXd& motion) const
{
  const int k = numDofs();
  std::vector<float> w(2 * k);
  sample(x, y, w.data());
  Eigen::Vector2d f = Eigen::Vector2d::Zero();
  for (int d = 0; d < k; ++d)
  {
    f.x() += w[2 * d] * motion[d];
    f.y() += w[2 * d + 1] * motion[d];
  }
  return f;
}

BasisFlowField BasisFlowField::analytic(const PinholeCamera& camera, const Eigen::Isometry3d& T_base_camera,
                                        const std::vector<Dof>& dofs, int grid_cols, int grid_rows,
                                        const std::function<double(double, double)>& inverse_depth,
                                        const std::string& provenance)
{
  BasisFlowField f(camera, T_base_camera, dofs, grid_cols, grid_rows);
  // A base twist ξ_b moves the camera by Ad(T_camera_base) ξ_b.
  Eigen::Matrix<double, 6, 6> ad;
  {
    const Eigen::Isometry3d T_cb = T_base_camera.inverse();
    const Eigen::Matrix3d R = T_cb.linear();
    ad.setZero();
    ad.topLeftCorner<3, 3>() = R;
    const Eigen::Vector3d p = T_cb.translation();
    Eigen::Matrix3d P;
    P << 0, -p.z(), p.y(), p.z(), 0, -p.x(), -p.y(), p.x(), 0;
    ad.topRightCorner<3, 3>() = P * R;
    ad.bottomRightCorner<3, 3>() = R;
  }
  for (int j = 0; j < grid_rows; ++j)
  {
    for (int i = 0; i < grid_cols; ++i)
    {
      const double x = f.nodeX(i), y = f.nodeY(j);
      const Eigen::Matrix<double, 2, 6> W6 = flowJacobian(camera, x, y, inverse_depth(x, y)) * ad;
      auto n = f.node(i, j);
      for (size_t d = 0; d < dofs.size(); ++d)
      {
        n.col(static_cast<int>(d)) = W6.col(static_cast<int>(dofs[d])).cast<float>();
      }
    }
  }
  f.provenance = provenance;
  return f;
}

std::function<double(double, double)> constantInverseDepth(double depth_m)
{
  if (!(depth_m > 0.0) || !std::isfinite(depth_m))
  {
    throw std::invalid_argument("constant depth must be positive and finite");
  }
  return [depth_m](double, double) { return 1.0 / depth_m; };
}

std::function<double(double, double)> groundPlaneInverseDepth(const PinholeCamera& camera,
                                                              const Eigen::Isometry3d& T_base_camera,
                                                              double max_range_m)
{
  const Eigen::Matrix3d R = T_base_camera.linear();
  const double h = T_base_camera.translation().z();
  if (!(h > 0.0))
  {
    throw std::invalid_argument("ground-plane basis needs the camera above the floor (base z > 0)");
  }
  return [camera, R, h, max_range_m](double x, double y) {
    const Eigen::Vector3d ray((x - camera.cx) / camera.fx, (y - camera.cy) / camera.fy, 1.0);
    const double down = -(R * ray).z();  // metres of drop per metre of optical depth
    const double rho_min = 1.0 / max_range_m;
    if (down <= 0.0)
    {
      return rho_min;
    }
    return std::max(down / h, rho_min);  // Z = h / down
  };
}

BasisFlowField BasisFlowField::resampled(int factor) const
{
  if (factor < 1)
    throw std::invalid_argument("downsampling factor must be >= 1");
  if (factor == 1)
    return *this;
  PinholeCamera c = camera_;
  c.width = camera_.width / factor;
  c.height = camera_.height / factor;
  c.fx = camera_.fx / factor;
  c.fy = camera_.fy / factor;
  c.cx = (camera_.cx + 0.5) / factor - 0.5;
  c.cy = (camera_.cy + 0.5) / factor - 0.5;
  BasisFlowField f(c, T_base_camera_, dofs_, cols_, rows_);
  const int k2 = 2 * numDofs();
  std::vector<float> w(static_cast<size_t>(k2));
  if (!translation_rel_var.empty())
    f.translation_rel_var.resize(translation_rel_var.size());
  for (int j = 0; j < rows_; ++j)
  {
    for (int i = 0; i < cols_; ++i)
    {
      const double x = (f.nodeX(i) + 0.5) * factor - 0.5, y = (f.nodeY(j) + 0.5) * factor - 0.5;
      sample(x, y, w.data());
      float* out = &f.data_[(static_cast<size_t>(j) * cols_ + i) * k2];
      for (int q = 0; q < k2; ++q)
        out[q] = w[static_cast<size_t>(q)] / factor;
      if (!translation_rel_var.empty())
        f.translation_rel_var[static_cast<size_t>(j) * cols_ + i] = sampleRelVar(x, y);
    }
  }
  f.provenance = provenance + " (resampled for images downsampled by " + std::to_string(factor) + ")";
  f.covariance_model = covariance_model;
  return f;
}

// ---------------------------------------------------------------------------------------- I/O

void BasisFlowField::save(const std::string& path) const
{
  cv::FileStorage fs(path, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_JSON);
  if (!fs.isOpened())
  {
    throw BasisFileError("cannot write basis file '" + path + "'");
  }
  const int k = numDofs();
  fs << "format" << kFormat << "version" << kVersion;
  fs << "provenance" << provenance;
  fs << "image_width" << camera_.width << "image_height" << camera_.height;
  fs << "intrinsics"
     << "{" << "fx" << camera_.fx << "fy" << camera_.fy << "cx" << camera_.cx << "cy" << camera_.cy << "}";
  cv::Mat T(4, 4, CV_64F);
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      T.at<double>(r, c) = T_base_camera_.matrix()(r, c);
  fs << "T_base_camera" << T;
  fs << "grid_cols" << cols_ << "grid_rows" << rows_;
  fs << "grid_layout"
     << "nodes row-major (row j, column i) at pixel (i*(width-1)/(cols-1), j*(height-1)/(rows-1)); per node (u, v) of each dof in turn";
  fs << "dofs" << "[";
  for (Dof d : dofs_)
    fs << dofName(d);
  fs << "]";
  fs << "units" << "[";
  for (Dof d : dofs_)
    fs << (isTranslation(d) ? "px/m" : "px/rad");
  fs << "]";
  cv::Mat W(rows_ * cols_, 2 * k, CV_32F, const_cast<float*>(data_.data()));
  fs << "W" << W;
  if (!translation_rel_var.empty())
  {
    cv::Mat rv(rows_ * cols_, 1, CV_32F, const_cast<float*>(translation_rel_var.data()));
    fs << "translation_rel_var" << rv;
  }
  fs << "covariance_model"
     << "{";
  fs << "source" << covariance_model.source;
  cv::Mat hs(k, 1, CV_64F, const_cast<double*>(covariance_model.hessian_scale.data()));
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> mc = covariance_model.motion_coeff;
  cv::Mat mcm(k, k, CV_64F, mc.data());
  cv::Mat fl(k, 1, CV_64F, const_cast<double*>(covariance_model.floor.data()));
  fs << "hessian_scale" << hs << "motion_coeff" << mcm << "floor" << fl << "}";
  fs.release();
}

namespace
{
template <typename T>
T required(const cv::FileNode& root, const char* key, const std::string& path)
{
  const cv::FileNode n = root[key];
  if (n.empty() || n.isNone())
  {
    throw BasisFileError("basis file '" + path + "' lacks '" + key + "'");
  }
  T v;
  n >> v;
  return v;
}

cv::Mat requiredMat(const cv::FileNode& root, const char* key, int rows, int cols, int type, const std::string& path)
{
  // The declared size is checked before OpenCV allocates it: a corrupt file must not ask for a
  // matrix of any size it likes (a fuzzed file asked for 64 GB).
  const cv::FileNode n = root[key];
  const cv::FileNode r = n.isMap() ? n["rows"] : cv::FileNode(), c = n.isMap() ? n["cols"] : cv::FileNode();
  const cv::FileNode data = n.isMap() ? n["data"] : cv::FileNode();
  if (!n.empty() && !n.isNone() &&
      (!r.isInt() || !c.isInt() || static_cast<int>(r) != rows || static_cast<int>(c) != cols || !data.isSeq() ||
       data.size() != static_cast<size_t>(rows) * static_cast<size_t>(cols) * CV_MAT_CN(type)))
  {
    std::ostringstream os;
    os << "basis file '" << path << "': '" << key << "' is not a " << rows << "x" << cols << " matrix with "
       << static_cast<size_t>(rows) * cols * CV_MAT_CN(type) << " values";
    throw BasisFileError(os.str());
  }
  cv::Mat m = required<cv::Mat>(root, key, path);
  if (m.rows != rows || m.cols != cols || m.type() != type)
  {
    std::ostringstream os;
    os << "basis file '" << path << "': '" << key << "' is " << m.rows << "x" << m.cols << " of OpenCV type "
       << m.type() << ", expected " << rows << "x" << cols << " of type " << type;
    throw BasisFileError(os.str());
  }
  return m;
}
}  // namespace

BasisFlowField BasisFlowField::load(const std::string& path)
{
  cv::FileStorage fs;
  try
  {
    if (!fs.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_JSON))
    {
      throw BasisFileError("cannot open basis file '" + path + "'");
    }
  }
  catch (const cv::Exception& e)
  {
    throw BasisFileError("basis file '" + path + "' is corrupt or truncated: " + e.msg);
  }
  try
  {
    const cv::FileNode root = fs.root();
    if (required<std::string>(root, "format", path) != kFormat)
    {
      throw BasisFileError("'" + path + "' is not a hfr_egomotion basis file");
    }
    const int version = required<int>(root, "version", path);
    if (version != kVersion)
    {
      throw BasisFileError("basis file '" + path + "' has version " + std::to_string(version) + ", this build reads " +
                           std::to_string(kVersion));
    }
    PinholeCamera cam;
    cam.width = required<int>(root, "image_width", path);
    cam.height = required<int>(root, "image_height", path);
    const cv::FileNode in = root["intrinsics"];
    if (!in.isMap())
    {
      throw BasisFileError("basis file '" + path + "' lacks 'intrinsics'");
    }
    cam.fx = required<double>(in, "fx", path);
    cam.fy = required<double>(in, "fy", path);
    cam.cx = required<double>(in, "cx", path);
    cam.cy = required<double>(in, "cy", path);
    if (!cam.valid())
    {
      throw BasisFileError("basis file '" + path + "' has invalid image size or intrinsics");
    }
    const cv::Mat T = requiredMat(root, "T_base_camera", 4, 4, CV_64F, path);
    Eigen::Isometry3d Tbc = Eigen::Isometry3d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c)
        Tbc.matrix()(r, c) = T.at<double>(r, c);
    const int cols = required<int>(root, "grid_cols", path);
    const int rows = required<int>(root, "grid_rows", path);
    if (cols < 2 || rows < 2 || cols > 4096 || rows > 4096)
    {
      throw BasisFileError("basis file '" + path + "' has an invalid grid size");
    }
    std::vector<Dof> dofs;
    const cv::FileNode dn = root["dofs"];
    if (!dn.isSeq() || dn.size() == 0 || dn.size() > 6)
    {
      throw BasisFileError("basis file '" + path + "' lacks a list of 1–6 'dofs'");
    }
    for (const auto& n : dn)
    {
      try
      {
        dofs.push_back(dofFromName(static_cast<std::string>(n)));
      }
      catch (const std::invalid_argument& e)
      {
        throw BasisFileError("basis file '" + path + "': " + e.what());
      }
    }
    BasisFlowField f(cam, Tbc, dofs, cols, rows);
    const int k = f.numDofs();
    const cv::Mat W = requiredMat(root, "W", rows * cols, 2 * k, CV_32F, path);
    std::copy(W.ptr<float>(), W.ptr<float>() + W.total(), f.data_.begin());
    f.provenance = required<std::string>(root, "provenance", path);
    if (!root["translation_rel_var"].empty())
    {
      const cv::Mat rv = requiredMat(root, "translation_rel_var", rows * cols, 1, CV_32F, path);
      f.translation_rel_var.assign(rv.ptr<float>(), rv.ptr<float>() + rv.total());
      for (float v : f.translation_rel_var)
        if (!(v >= 0.0f) || !std::isfinite(v))
          throw BasisFileError("basis file '" + path + "' holds invalid translation_rel_var values");
    }
    const cv::FileNode cm = root["covariance_model"];
    if (!cm.isMap())
    {
      throw BasisFileError("basis file '" + path + "' lacks 'covariance_model'");
    }
    f.covariance_model.source = required<std::string>(cm, "source", path);
    const cv::Mat hs = requiredMat(cm, "hessian_scale", k, 1, CV_64F, path);
    const cv::Mat mc = requiredMat(cm, "motion_coeff", k, k, CV_64F, path);
    const cv::Mat fl = requiredMat(cm, "floor", k, 1, CV_64F, path);
    for (int i = 0; i < k; ++i)
    {
      f.covariance_model.hessian_scale[i] = hs.at<double>(i, 0);
      f.covariance_model.floor[i] = fl.at<double>(i, 0);
      for (int j = 0; j < k; ++j)
        f.covariance_model.motion_coeff(i, j) = mc.at<double>(i, j);
    }
    for (float v : f.data_)
    {
      if (!std::isfinite(v))
      {
        throw BasisFileError("basis file '" + path + "' holds non-finite flow values");
      }
    }
    return f;
  }
  catch (const cv::Exception& e)
  {
    throw BasisFileError("basis file '" + path + "' is corrupt or truncated: " + e.msg);
  }
}

bool BasisFlowField::operator==(const BasisFlowField& o) const
{
  return camera_.width == o.camera_.width && camera_.height == o.camera_.height && camera_.fx == o.camera_.fx &&
         camera_.fy == o.camera_.fy && camera_.cx == o.camera_.cx && camera_.cy == o.camera_.cy &&
         T_base_camera_.matrix() == o.T_base_camera_.matrix() && dofs_ == o.dofs_ && cols_ == o.cols_ &&
         rows_ == o.rows_ && data_ == o.data_ && provenance == o.provenance &&
         translation_rel_var == o.translation_rel_var &&
         covariance_model.source == o.covariance_model.source &&
         covariance_model.hessian_scale == o.covariance_model.hessian_scale &&
         covariance_model.motion_coeff == o.covariance_model.motion_coeff &&
         covariance_model.floor == o.covariance_model.floor;
}

}  // namespace hfr_egomotion

namespace hfr_egomotion
{
InverseDepthGrid::InverseDepthGrid(int grid_cols, int grid_rows, int width, int height)
  : cols_(grid_cols)
  , rows_(grid_rows)
  , width_(width)
  , height_(height)
  , sum_(static_cast<size_t>(grid_cols) * grid_rows, 0.0)
  , sum2_(static_cast<size_t>(grid_cols) * grid_rows, 0.0)
  , count_(static_cast<size_t>(grid_cols) * grid_rows, 0.0)
{
  if (grid_cols < 2 || grid_rows < 2 || width < 2 || height < 2)
    throw std::invalid_argument("inverse-depth grid needs at least 2×2 nodes and a valid image size");
}

void InverseDepthGrid::add(const cv::Mat& depth_m)
{
  if (depth_m.type() != CV_32F || depth_m.cols != width_ || depth_m.rows != height_)
    throw std::invalid_argument("depth image has the wrong size or type (CV_32F metres expected)");
  const double sx = (width_ - 1.0) / (cols_ - 1), sy = (height_ - 1.0) / (rows_ - 1);
  for (int r = 0; r < height_; ++r)
  {
    const float* d = depth_m.ptr<float>(r);
    const size_t j = static_cast<size_t>(std::lround(r / sy));
    for (int c = 0; c < width_; ++c)
    {
      if (!(d[c] > 0.0f) || !std::isfinite(d[c]))
        continue;
      const size_t n = j * cols_ + static_cast<size_t>(std::lround(c / sx));
      const double rho = 1.0 / d[c];
      sum_[n] += rho;
      sum2_[n] += rho * rho;
      count_[n] += 1.0;
    }
  }
  ++frames_;
}

std::vector<float> InverseDepthGrid::relativeVariance() const
{
  std::vector<float> out(sum_.size(), 0.0f);
  for (size_t i = 0; i < sum_.size(); ++i)
  {
    if (count_[i] < 2.0 || sum_[i] <= 0.0)
      continue;
    const double m = sum_[i] / count_[i];
    const double var = std::max(0.0, sum2_[i] / count_[i] - m * m);
    out[i] = static_cast<float>(var / (m * m));
  }
  return out;
}

std::function<double(double, double)> InverseDepthGrid::field() const
{
  double total = 0.0, n = 0.0;
  for (size_t i = 0; i < sum_.size(); ++i)
  {
    total += sum_[i];
    n += count_[i];
  }
  if (n <= 0.0)
    throw std::runtime_error("inverse-depth grid holds no valid depth");
  std::vector<double> rho(sum_.size());
  for (size_t i = 0; i < sum_.size(); ++i)
    rho[i] = count_[i] > 0.0 ? sum_[i] / count_[i] : total / n;
  const int cols = cols_, rows = rows_;
  const double sx = (width_ - 1.0) / (cols_ - 1), sy = (height_ - 1.0) / (rows_ - 1);
  return [rho, cols, rows, sx, sy](double x, double y) {
    const long i = std::clamp(std::lround(x / sx), 0L, static_cast<long>(cols - 1));
    const long j = std::clamp(std::lround(y / sy), 0L, static_cast<long>(rows - 1));
    return rho[static_cast<size_t>(j * cols + i)];
  };
}
}  // namespace hfr_egomotion
