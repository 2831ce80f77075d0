#include "hfr_egomotion/data/renderer.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "street.h"

namespace hfr_egomotion
{
namespace
{
constexpr double kDeg = M_PI / 180.0;

uint64_t mix64(uint64_t z)
{
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Deterministic uniform in [0, 1) from a counter-based stream.
double uniform(uint64_t& state)
{
  state = mix64(state);
  return (state >> 11) * (1.0 / 9007199254740992.0);
}

double uniformIn(uint64_t& state, double lo, double hi)
{
  return lo + (hi - lo) * uniform(state);
}

// Lattice value in [−1, 1].
inline double lattice(int64_t i, int64_t j, uint64_t seed)
{
  const uint64_t h = mix64(seed ^ mix64(static_cast<uint64_t>(i) * 0x632be59bd9b4e019ULL + static_cast<uint64_t>(j)));
  return (h >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

inline double quintic(double t)
{
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// C2-smooth value noise.
double valueNoise(double x, double y, uint64_t seed)
{
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t i = static_cast<int64_t>(fx), j = static_cast<int64_t>(fy);
  const double a = quintic(x - fx), b = quintic(y - fy);
  const double v00 = lattice(i, j, seed), v10 = lattice(i + 1, j, seed);
  const double v01 = lattice(i, j + 1, seed), v11 = lattice(i + 1, j + 1, seed);
  return (1 - b) * ((1 - a) * v00 + a * v10) + b * ((1 - a) * v01 + a * v11);
}

double wrapAngle(double a)
{
  return std::atan2(std::sin(a), std::cos(a));
}
}  // namespace

bool parseScene(const std::string& s, SceneType& out)
{
  if (s == "corridor")
    out = SceneType::Corridor;
  else if (s == "room")
    out = SceneType::Room;
  else if (s == "street")
    out = SceneType::Street;
  else
    return false;
  return true;
}

bool parseTrajectory(const std::string& s, TrajectoryType& out)
{
  if (s == "pioneer")
    out = TrajectoryType::Pioneer;
  else if (s == "6dof")
    out = TrajectoryType::SixDof;
  else if (s == "rotation")
    out = TrajectoryType::PureRotation;
  else if (s == "forward")
    out = TrajectoryType::PureForward;
  else if (s == "car")
    out = TrajectoryType::Car;
  else
    return false;
  return true;
}

std::string sceneName(SceneType s)
{
  switch (s)
  {
    case SceneType::Corridor:
      return "corridor";
    case SceneType::Room:
      return "room";
    case SceneType::Street:
      return "street";
  }
  return "?";
}

std::string trajectoryName(TrajectoryType t)
{
  switch (t)
  {
    case TrajectoryType::Pioneer:
      return "pioneer";
    case TrajectoryType::SixDof:
      return "6dof";
    case TrajectoryType::PureRotation:
      return "rotation";
    case TrajectoryType::PureForward:
      return "forward";
    case TrajectoryType::Car:
      return "car";
  }
  return "?";
}

RenderConfig RenderConfig::forScene(SceneType scene)
{
  RenderConfig c;
  c.scene = scene;
  if (scene == SceneType::Street)
  {
    c.trajectory = TrajectoryType::Car;
    c.width = 1024;
    c.height = 320;
    c.hfov_deg = 80.0;
    c.mount_forward_m = 1.0;
    c.mount_left_m = 0.0;
    c.mount_up_m = 1.6;
    c.mount_pitch_down_rad = 0.0;
  }
  return c;
}

std::string RenderConfig::validate() const
{
  std::ostringstream os;
  if ((scene == SceneType::Street) != (trajectory == TrajectoryType::Car))
    os << "the street scene and the car trajectory go together; ";
  if (width < 16 || height < 16 || width > 8192 || height > 8192)
    os << "image size must be 16..8192 pixels; ";
  if (!(hfov_deg > 1.0 && hfov_deg < 170.0))
    os << "hfov_deg must be in (1, 170); ";
  if (!(fps > 0.0 && fps <= 10000.0))
    os << "fps must be in (0, 10000]; ";
  if (frames < 1 || frames > 1000000)
    os << "frames must be 1..1000000; ";
  if (!(noise_sigma_dn >= 0.0 && noise_sigma_dn < 100.0))
    os << "noise_sigma_dn must be in [0, 100); ";
  if (!(brightness_jitter >= 0.0 && brightness_jitter < 0.5))
    os << "brightness_jitter must be in [0, 0.5); ";
  if (supersample < 1 || supersample > 8)
    os << "supersample must be 1..8; ";
  if (!std::isfinite(mount_forward_m) || !std::isfinite(mount_left_m) || !(std::abs(mount_left_m) < 1.0) ||
      !(mount_up_m >= 0.0 && mount_up_m < 2.0) || !(std::abs(mount_pitch_down_rad) < 1.2))
    os << "camera mount out of range (|left| < 1 m, 0 ≤ up < 2 m, |pitch| < 1.2 rad); ";
  return os.str();
}

PinholeCamera RenderConfig::camera() const
{
  return PinholeCamera::fromFov(width, height, hfov_deg);
}

Eigen::Isometry3d RenderConfig::baseToCamera() const
{
  return cameraMount(mount_forward_m, mount_left_m, mount_up_m, mount_pitch_down_rad);
}

// ------------------------------------------------------------------------------ trajectory

double Trajectory::Sine::operator()(double t) const
{
  return a * std::sin(2.0 * M_PI * f * t + p);
}

double Trajectory::Sine::rate(double t) const
{
  return a * 2.0 * M_PI * f * std::cos(2.0 * M_PI * f * t + p);
}

Trajectory::Trajectory(const RenderConfig& c, double duration_s)
  : type_(c.trajectory), scene_(c.scene), rig_height_(c.rig_height_m)
{
  uint64_t s = mix64(c.seed * 0x2545f4914f6cdd1dULL + 17);
  auto sine = [&s](double a_lo, double a_hi, double f_lo, double f_hi) {
    return Sine{ uniformIn(s, a_lo, a_hi), uniformIn(s, f_lo, f_hi), uniformIn(s, 0.0, 2.0 * M_PI) };
  };
  const bool room = c.scene == SceneType::Room;
  // Pitch from rough terrain: two components at 2–5 Hz, at most 2° together.
  const double pa = uniformIn(s, 1.0, 1.4) * kDeg;
  pitch_ = { sine(0.55 * pa, 0.6 * pa, 2.0, 3.5), sine(0.4 * pa, 0.45 * pa, 3.5, 5.0) };
  // Forward speed within 0.5–1.5 m/s (a room's circle is slower).
  speed_ = room ? std::vector<Sine>{ sine(0.03, 0.05, 0.2, 0.5) } : std::vector<Sine>{ sine(0.3, 0.45, 0.15, 0.5) };
  // Steering: yaw-rate swings up to ~25°/s at 0.5–2 Hz; a centring servo keeps the heading
  // within a few degrees of the corridor axis.
  yaw_rate_ = { sine(12 * kDeg, 18 * kDeg, 0.5, 1.0), sine(5 * kDeg, 8 * kDeg, 1.0, 2.0) };
  for (int a = 0; a < 3; ++a)
  {
    pos_[a] = { sine(0.08, 0.15, 0.2, 0.6), sine(0.02, 0.05, 0.6, 1.5) };
  }
  ang_[0] = { sine(3 * kDeg, 6 * kDeg, 0.2, 0.8) };                                       // roll
  ang_[1] = { sine(4 * kDeg, 8 * kDeg, 0.2, 0.8), sine(1 * kDeg, 2 * kDeg, 0.8, 2.0) };  // pitch
  ang_[2] = { sine(8 * kDeg, 15 * kDeg, 0.15, 0.6), sine(2 * kDeg, 4 * kDeg, 0.6, 1.5) };  // yaw

  // Planar motion of ground robots, integrated (midpoint rule) on a fine grid.
  dt_ = 1.0 / 2000.0;
  const int n = static_cast<int>(std::ceil(duration_s / dt_)) + 2;
  planar_.resize(static_cast<size_t>(n));
  if (type_ == TrajectoryType::Car)
  {
    // Along the street's route at its speed profile (at most 15 m/s: the route is long enough).
    // The suspension: pitch from braking and accelerating (0.4°/(m/s²), nose down when braking),
    // roll from the lateral acceleration (0.5°/(m/s²), outwards), and the road's small pitch,
    // roll and bounce.
    route_ = std::make_shared<const street::Route>(c.seed, std::max(300.0, duration_s * 15.0 + 120.0));
    const std::vector<Sine> road_pitch = { sine(0.2 * kDeg, 0.4 * kDeg, 1.0, 2.0),
                                           sine(0.05 * kDeg, 0.15 * kDeg, 3.0, 6.0) };
    const std::vector<Sine> road_roll = { sine(0.1 * kDeg, 0.3 * kDeg, 0.8, 2.0) };
    const std::vector<Sine> bounce = { sine(0.005, 0.012, 1.2, 2.0) };
    auto sum = [](const std::vector<Sine>& sines, double t) {
      double v = 0.0;
      for (const auto& sn : sines)
        v += sn(t);
      return v;
    };
    double along = 0.0;
    for (int i = 0; i < n; ++i)
    {
      const double t = i * dt_;
      const street::PathPoint q = route_->at(along);
      double dv_ds = 0.0;
      const double v = route_->speed(along, &dv_ds);
      const double a_long = v * dv_ds, a_lat = v * v * q.curvature;
      planar_[static_cast<size_t>(i)] = { q.x, q.y, q.yaw, -0.4 * kDeg * a_long + sum(road_pitch, t),
                                          0.5 * kDeg * a_lat + sum(road_roll, t), sum(bounce, t) };
      along += dt_ * route_->speed(along + 0.5 * dt_ * v);
    }
    return;
  }
  const double R = 1.2, cx = 3.0, cy = 2.0;
  PlanarState st = room ? PlanarState{ cx, cy - R, 0.0 } : PlanarState{ 1.0, 0.0, 0.0 };
  auto rates = [&](const PlanarState& q, double t, double& v, double& w) {
    if (type_ == TrajectoryType::PureForward)
    {
      v = 1.0;
      for (const auto& sn : speed_)
        v += sn(t);
      w = 0.0;
      return;
    }
    if (room)
    {
      v = 0.55;
      for (const auto& sn : speed_)
        v += sn(t);
      // Circle of radius R about the room centre, counter-clockwise, with a heading servo.
      const double dx = q.x - cx, dy = q.y - cy;
      const double r = std::hypot(dx, dy);
      const double heading = std::atan2(dy, dx) + 0.5 * M_PI + 0.8 * (r - R);
      w = v / R + 2.0 * wrapAngle(heading - q.yaw) + 0.3 * yaw_rate_[1](t);
    }
    else
    {
      v = 1.0;
      for (const auto& sn : speed_)
        v += sn(t);
      // Weaving along the corridor, held near its centre line.
      w = yaw_rate_[0](t) + yaw_rate_[1](t) - 1.5 * q.y - 1.5 * q.yaw;
    }
    w = std::clamp(w, -30 * kDeg, 30 * kDeg);
    v = std::clamp(v, 0.5, 1.5);
  };
  for (int i = 0; i < n; ++i)
  {
    planar_[static_cast<size_t>(i)] = st;
    const double t = i * dt_;
    double v1, w1, v2, w2;
    rates(st, t, v1, w1);
    PlanarState mid{ st.x + 0.5 * dt_ * v1 * std::cos(st.yaw), st.y + 0.5 * dt_ * v1 * std::sin(st.yaw),
                     st.yaw + 0.5 * dt_ * w1 };
    rates(mid, t + 0.5 * dt_, v2, w2);
    st = { st.x + dt_ * v2 * std::cos(mid.yaw), st.y + dt_ * v2 * std::sin(mid.yaw), st.yaw + dt_ * w2 };
  }
}

Eigen::Isometry3d Trajectory::basePose(double t) const
{
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  if (type_ == TrajectoryType::SixDof || type_ == TrajectoryType::PureRotation)
  {
    double a[3] = { 0, 0, 0 }, p[3] = { 0, 0, 0 };
    for (int i = 0; i < 3; ++i)
    {
      for (const auto& sn : ang_[i])
        a[i] += sn(t);
      for (const auto& sn : pos_[i])
        p[i] += sn(t);
    }
    if (type_ == TrajectoryType::PureRotation)
    {
      a[0] = 0.0;  // yaw and pitch only
      p[0] = p[1] = p[2] = 0.0;
    }
    const Eigen::Vector3d centre = scene_ == SceneType::Room ? Eigen::Vector3d(3.0, 2.0, rig_height_)
                                                             : Eigen::Vector3d(4.0, 0.0, rig_height_);
    const Eigen::Vector3d drift =
        (scene_ == SceneType::Corridor && type_ == TrajectoryType::SixDof) ? Eigen::Vector3d(0.5 * t, 0, 0)
                                                                           : Eigen::Vector3d::Zero();
    T.translation() = centre + drift + Eigen::Vector3d(p[0], p[1], p[2]);
    T.linear() = (Eigen::AngleAxisd(a[2], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(a[1], Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(a[0], Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    if (scene_ == SceneType::Room && type_ == TrajectoryType::SixDof)
    {
      // Look around the room rather than at one wall.
      T.linear() = Eigen::AngleAxisd(0.6 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix() * T.linear();
    }
    return T;
  }
  const double fi = std::clamp(t / dt_, 0.0, static_cast<double>(planar_.size() - 2));
  const size_t i = static_cast<size_t>(fi);
  const double a = fi - i;
  const PlanarState& s0 = planar_[i];
  const PlanarState& s1 = planar_[i + 1];
  const double x = (1 - a) * s0.x + a * s1.x, y = (1 - a) * s0.y + a * s1.y, yaw = (1 - a) * s0.yaw + a * s1.yaw;
  double pitch = 0.0;
  if (type_ == TrajectoryType::Pioneer)
  {
    for (const auto& sn : pitch_)
      pitch += sn(t);
  }
  if (type_ == TrajectoryType::Car)
  {
    // The car's body on its suspension, about base_link's origin on the road.
    const double roll = (1 - a) * s0.roll + a * s1.roll;
    pitch = (1 - a) * s0.pitch + a * s1.pitch;
    T.translation() = Eigen::Vector3d(x, y, (1 - a) * s0.z + a * s1.z);
    T.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                  Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    return T;
  }
  T.translation() = Eigen::Vector3d(x, y, 0.0);
  // Terrain pitches the base about its origin on the floor.
  T.linear() =
      (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY())).toRotationMatrix();
  return T;
}

// ----------------------------------------------------------------------------------- scene

Scene::Scene(SceneType type, uint64_t seed, const std::vector<RenderConfig::Box>& extra_boxes,
             const street::Route* route)
{
  uint64_t s = mix64(seed * 0x9e3779b97f4a7c15ULL + 3);
  if (type == SceneType::Street)
  {
    if (!route)
      throw std::invalid_argument("the street scene needs the car's route");
    // The road: one textured plane; the sky: untextured and bright, at infinity.
    Quad ground;
    ground.axis = 2;
    ground.pos = 0.0;
    ground.lo[0] = ground.lo[1] = -1e5;
    ground.hi[0] = ground.hi[1] = 1e5;
    ground.albedo = 0.33;
    ground.seed = mix64(s++);
    quads_.push_back(ground);
    sky_ = 0.8f;
    for (const street::Box& b : street::buildings(*route, seed))
      addBox(b.lo, b.hi, s);
  }
  else if (type == SceneType::Corridor)
  {
    addRoomInterior(Eigen::Vector3d(0.0, -1.5, 0.0), Eigen::Vector3d(30.0, 1.5, 2.5), s);
  }
  else
  {
    addRoomInterior(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(6.0, 4.0, 2.5), s);
    const double boxes[5][4] = { { 0.3, 1.0, 0.3, 1.0 }, { 5.0, 5.7, 0.2, 0.9 }, { 0.2, 0.8, 3.1, 3.8 },
                                 { 5.1, 5.8, 3.0, 3.8 }, { 2.75, 3.25, 1.75, 2.25 } };
    for (const auto& b : boxes)
    {
      addBox(Eigen::Vector3d(b[0], b[2], 0.0), Eigen::Vector3d(b[1], b[3], uniformIn(s, 0.4, 1.2)), s);
    }
  }
  for (const auto& b : extra_boxes)
    addBox(b.lo, b.hi, s);
  if (type == SceneType::Street)
    buildGrid();
}

void Scene::buildGrid()
{
  // The x, y extent of each quad (axes in the order axis+1, axis+2 of its bounds).
  auto extent = [](const Quad& q, double lo[2], double hi[2]) {
    for (int k = 0; k < 2; ++k)
    {
      lo[k] = q.pos;
      hi[k] = q.pos;
    }
    for (int b = 0; b < 2; ++b)
    {
      const int a = (q.axis + 1 + b) % 3;
      if (a < 2)
      {
        lo[a] = q.lo[b];
        hi[a] = q.hi[b];
      }
    }
  };
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  std::vector<int> bounded;
  for (size_t i = 0; i < quads_.size(); ++i)
  {
    double lo[2], hi[2];
    extent(quads_[i], lo, hi);
    if (hi[0] - lo[0] > 1e4 || hi[1] - lo[1] > 1e4)
    {
      grid_.unbounded.push_back(static_cast<int>(i));
      continue;
    }
    bounded.push_back(static_cast<int>(i));
    xmin = std::min(xmin, lo[0]);
    ymin = std::min(ymin, lo[1]);
    xmax = std::max(xmax, hi[0]);
    ymax = std::max(ymax, hi[1]);
    const int a2 = (quads_[i].axis + 2) % 3, a1 = (quads_[i].axis + 1) % 3;
    grid_.z_max = std::max({ grid_.z_max, quads_[i].axis == 2 ? quads_[i].pos : 0.0,
                             a1 == 2 ? quads_[i].hi[0] : 0.0, a2 == 2 ? quads_[i].hi[1] : 0.0 });
  }
  if (bounded.empty())
    return;
  grid_.on = true;
  grid_.x0 = xmin - 1.0;
  grid_.y0 = ymin - 1.0;
  grid_.nx = static_cast<int>(std::ceil((xmax + 1.0 - grid_.x0) / grid_.cell));
  grid_.ny = static_cast<int>(std::ceil((ymax + 1.0 - grid_.y0) / grid_.cell));
  std::vector<std::vector<int>> cells(static_cast<size_t>(grid_.nx) * grid_.ny);
  for (int i : bounded)
  {
    double lo[2], hi[2];
    extent(quads_[i], lo, hi);
    const int i0 = static_cast<int>((lo[0] - grid_.x0) / grid_.cell), i1 = static_cast<int>((hi[0] - grid_.x0) / grid_.cell);
    const int j0 = static_cast<int>((lo[1] - grid_.y0) / grid_.cell), j1 = static_cast<int>((hi[1] - grid_.y0) / grid_.cell);
    for (int j = j0; j <= std::min(j1, grid_.ny - 1); ++j)
      for (int k = i0; k <= std::min(i1, grid_.nx - 1); ++k)
        cells[static_cast<size_t>(j) * grid_.nx + k].push_back(i);
  }
  grid_.start.assign(cells.size() + 1, 0);
  for (size_t c = 0; c < cells.size(); ++c)
  {
    grid_.start[c + 1] = grid_.start[c] + static_cast<int>(cells[c].size());
    grid_.items.insert(grid_.items.end(), cells[c].begin(), cells[c].end());
  }
}

void Scene::addRoomInterior(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, uint64_t& s)
{
  for (int axis = 0; axis < 3; ++axis)
  {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    for (int side = 0; side < 2; ++side)
    {
      Quad q;
      q.axis = axis;
      q.pos = side == 0 ? lo[axis] : hi[axis];
      q.lo[0] = lo[a1];
      q.hi[0] = hi[a1];
      q.lo[1] = lo[a2];
      q.hi[1] = hi[a2];
      q.albedo = axis == 2 ? (side == 0 ? uniformIn(s, 0.3, 0.4) : uniformIn(s, 0.5, 0.55)) : uniformIn(s, 0.42, 0.52);
      q.seed = mix64(s++);
      quads_.push_back(q);
    }
  }
}

void Scene::addBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, uint64_t& s)
{
  const size_t first = quads_.size();
  addRoomInterior(lo, hi, s);
  // Its bottom face lies on the floor and is never seen.
  quads_.erase(quads_.begin() + static_cast<long>(first) + 4);
  for (size_t i = first; i < quads_.size(); ++i)
    quads_[i].albedo = uniformIn(s, 0.2, 0.8);
}

float Scene::texture(const Quad& q, double s, double t, double footprint) const
{
  // Octaves from 2 m down to 4 mm with amplitude ∝ λ^0.32; each fades out between four and two
  // pixel footprints so nothing aliases.
  double sum = 0.0;
  double lambda = 2.0, amp = 0.25;
  for (int o = 0; o < 10; ++o)
  {
    const double px = lambda / footprint;
    if (px < 2.0)
      break;
    const double w = std::min(1.0, 0.5 * (px - 2.0));
    sum += w * amp * valueNoise(s / lambda, t / lambda, q.seed + static_cast<uint64_t>(o));
    lambda *= 0.5;
    amp *= 0.8;  // 2^-0.32
  }
  return static_cast<float>(std::clamp(q.albedo * (1.0 + 1.6 * sum), 0.02, 0.98));
}

bool Scene::hitQuad(const Quad& q, const Eigen::Vector3d& o, const Eigen::Vector3d& d, double& best, double& s1,
                    double& s2) const
{
  const double dn = d[q.axis];
  if (std::abs(dn) < 1e-12)
    return false;
  const double t = (q.pos - o[q.axis]) / dn;
  if (t <= 1e-6 || t >= best)
    return false;
  const int a1 = (q.axis + 1) % 3, a2 = (q.axis + 2) % 3;
  const double u1 = o[a1] + t * d[a1], u2 = o[a2] + t * d[a2];
  if (u1 < q.lo[0] || u1 > q.hi[0] || u2 < q.lo[1] || u2 > q.hi[1])
    return false;
  best = t;
  s1 = u1;
  s2 = u2;
  return true;
}

bool Scene::shade(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double pixel_angle, float& intensity,
                  double& range) const
{
  double best = std::numeric_limits<double>::infinity();
  const Quad* hit = nullptr;
  double hs = 0.0, ht = 0.0;
  if (!grid_.on)
  {
    for (const Quad& q : quads_)
      if (hitQuad(q, o, d, best, hs, ht))
        hit = &q;
  }
  else
  {
    for (int i : grid_.unbounded)
      if (hitQuad(quads_[i], o, d, best, hs, ht))
        hit = &quads_[i];
    // Walk the grid's cells along the ray (2-D DDA) until the nearest hit lies before the next
    // cell, the ray leaves the grid, or it climbs above every building.
    const double x1 = grid_.x0 + grid_.nx * grid_.cell, y1 = grid_.y0 + grid_.ny * grid_.cell;
    double t_in = 0.0, t_out = best;
    const double lo[2] = { grid_.x0, grid_.y0 }, hi[2] = { x1, y1 };
    for (int a = 0; a < 2; ++a)
    {
      if (std::abs(d[a]) < 1e-12)
      {
        if (o[a] < lo[a] || o[a] > hi[a])
          t_out = -1.0;
        continue;
      }
      double ta = (lo[a] - o[a]) / d[a], tb = (hi[a] - o[a]) / d[a];
      if (ta > tb)
        std::swap(ta, tb);
      t_in = std::max(t_in, ta);
      t_out = std::min(t_out, tb);
    }
    if (t_in < t_out)
    {
      const double px = o.x() + t_in * d.x(), py = o.y() + t_in * d.y();
      int i = std::clamp(static_cast<int>((px - grid_.x0) / grid_.cell), 0, grid_.nx - 1);
      int j = std::clamp(static_cast<int>((py - grid_.y0) / grid_.cell), 0, grid_.ny - 1);
      const int step_i = d.x() > 0 ? 1 : -1, step_j = d.y() > 0 ? 1 : -1;
      const double inf = std::numeric_limits<double>::infinity();
      const double dt_i = std::abs(d.x()) > 1e-12 ? grid_.cell / std::abs(d.x()) : inf;
      const double dt_j = std::abs(d.y()) > 1e-12 ? grid_.cell / std::abs(d.y()) : inf;
      double next_i = std::abs(d.x()) > 1e-12 ? (grid_.x0 + (i + (step_i > 0)) * grid_.cell - o.x()) / d.x() : inf;
      double next_j = std::abs(d.y()) > 1e-12 ? (grid_.y0 + (j + (step_j > 0)) * grid_.cell - o.y()) / d.y() : inf;
      double t_cell = t_in;
      while (true)
      {
        if (d.z() > 0.0 && o.z() + t_cell * d.z() > grid_.z_max)
          break;
        const size_t c = static_cast<size_t>(j) * grid_.nx + i;
        for (int k = grid_.start[c]; k < grid_.start[c + 1]; ++k)
          if (hitQuad(quads_[grid_.items[k]], o, d, best, hs, ht))
            hit = &quads_[grid_.items[k]];
        const double t_exit = std::min(next_i, next_j);
        if (best <= t_exit || t_exit >= t_out)
          break;
        t_cell = t_exit;
        if (next_i < next_j)
        {
          i += step_i;
          next_i += dt_i;
        }
        else
        {
          j += step_j;
          next_j += dt_j;
        }
        if (i < 0 || j < 0 || i >= grid_.nx || j >= grid_.ny)
          break;
      }
    }
  }
  if (!hit)
    return false;
  const double cos_inc = std::max(std::abs(d[hit->axis]), 0.05);
  intensity = texture(*hit, hs, ht, best * pixel_angle / cos_inc);
  range = best;
  return true;
}

// -------------------------------------------------------------------------------- sequence

SequenceFrame groundTruth(const RenderedFrame& f)
{
  SequenceFrame s;
  s.index = f.index;
  s.stamp = f.stamp;
  s.T_odom_base = f.T_odom_base;
  s.motion = f.motion;
  return s;
}

namespace
{
const RenderConfig& validated(const RenderConfig& c)
{
  const std::string err = c.validate();
  if (!err.empty())
    throw std::invalid_argument("invalid render configuration: " + err);
  return c;
}
}  // namespace

SequenceRenderer::SequenceRenderer(const RenderConfig& config)
  : config_(validated(config))
  , camera_(config.camera())
  , T_base_camera_(config.baseToCamera())
  , trajectory_(config, config.frames / config.fps + 1.0)
  , scene_(config.scene, config.seed, config.extra_boxes, trajectory_.route())
{
}

Eigen::Isometry3d SequenceRenderer::basePose(int k) const
{
  return trajectory_.basePose(k / config_.fps);
}

void SequenceRenderer::render(int k, RenderedFrame& out, bool with_depth) const
{
  out.index = k;
  out.stamp = k / config_.fps;
  out.T_odom_base = basePose(k);
  out.motion = k > 0 ? relativeMotion(basePose(k - 1), out.T_odom_base) : Vector6d::Zero();
  const Eigen::Isometry3d T_wc = out.T_odom_base * T_base_camera_;
  const Eigen::Matrix3d R = T_wc.linear();
  const Eigen::Vector3d o = T_wc.translation();
  const int W = camera_.width, H = camera_.height, ss = config_.supersample;
  cv::Mat radiance(H, W, CV_32F);
  if (with_depth)
    out.depth.create(H, W, CV_32F);
  else
    out.depth.release();

#pragma omp parallel for schedule(dynamic, 4)
  for (int r = 0; r < H; ++r)
  {
    float* rad = radiance.ptr<float>(r);
    float* dep = with_depth ? out.depth.ptr<float>(r) : nullptr;
    for (int c = 0; c < W; ++c)
    {
      double acc = 0.0;
      for (int sy = 0; sy < ss; ++sy)
      {
        for (int sx = 0; sx < ss; ++sx)
        {
          const double x = c + (sx + 0.5) / ss - 0.5, y = r + (sy + 0.5) / ss - 0.5;
          const Eigen::Vector3d ray((x - camera_.cx) / camera_.fx, (y - camera_.cy) / camera_.fy, 1.0);
          const double n = ray.norm();
          // Angle one pixel subtends along this ray, for the texture's anti-aliasing.
          const double pixel_angle = 1.0 / (camera_.fx * n * n);
          float v = 0.0f;
          double range = 0.0;
          acc += scene_.shade(o, R * ray / n, pixel_angle, v, range) ? v : scene_.sky();
        }
      }
      rad[c] = static_cast<float>(acc / (ss * ss));
      if (dep)
      {
        const Eigen::Vector3d ray((c - camera_.cx) / camera_.fx, (r - camera_.cy) / camera_.fy, 1.0);
        const double n = ray.norm();
        float v;
        double range = 0.0;
        dep[c] = scene_.shade(o, R * ray / n, 1.0, v, range) ? static_cast<float>(range / n) : 0.0f;
      }
    }
  }

  // Sensor: brightness jitter, noise and quantisation from a stream seeded by (seed, frame).
  std::mt19937_64 rng(mix64(config_.seed * 1000003ULL + static_cast<uint64_t>(k)));
  std::normal_distribution<double> normal(0.0, 1.0);
  const double gain = 1.0 + config_.brightness_jitter * normal(rng);
  out.image.create(H, W, CV_8U);
  out.intensity.create(H, W, CV_32F);
  for (int r = 0; r < H; ++r)
  {
    const float* rad = radiance.ptr<float>(r);
    uint8_t* img = out.image.ptr<uint8_t>(r);
    float* inten = out.intensity.ptr<float>(r);
    for (int c = 0; c < W; ++c)
    {
      const double dn = std::clamp(255.0 * gain * rad[c] + config_.noise_sigma_dn * normal(rng), 0.0, 255.0);
      const double q = std::round(dn);
      img[c] = static_cast<uint8_t>(q);
      inten[c] = static_cast<float>((config_.quantize ? q : dn) / 255.0);
    }
  }
}

}  // namespace hfr_egomotion
