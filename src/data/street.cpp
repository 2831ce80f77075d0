#include "street.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace hfr_egomotion
{
namespace street
{
namespace
{
constexpr double kTableStep = 0.01;  // m, the turn's position table
constexpr double kHalfPi = 0.5 * M_PI;

struct Rng
{
  explicit Rng(uint64_t seed) : engine(seed) {}
  double operator()(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(engine); }
  std::mt19937_64 engine;
};

// Street k's direction and its left normal (exact axis vectors).
Eigen::Vector2d direction(int k)
{
  return k % 2 == 0 ? Eigen::Vector2d(1.0, 0.0) : Eigen::Vector2d(0.0, 1.0);
}

Eigen::Vector2d leftOf(const Eigen::Vector2d& u)
{
  return Eigen::Vector2d(-u.y(), u.x());
}

double smoothstep(double x, double* derivative)
{
  x = std::clamp(x, 0.0, 1.0);
  if (derivative)
    *derivative = 6.0 * x * (1.0 - x);
  return x * x * (3.0 - 2.0 * x);
}
}  // namespace

double Route::turnLength() const
{
  return kHalfPi * kTurnRadius + kRampLength;  // κ0 (constant + ramp) = π/2
}

double Route::turnCurvature(double s) const
{
  const double k0 = 1.0 / kTurnRadius, total = turnLength();
  if (s < kRampLength)
    return k0 * s / kRampLength;
  if (s > total - kRampLength)
    return k0 * std::max(0.0, total - s) / kRampLength;
  return k0;
}

double Route::turnHeading(double s) const
{
  const double k0 = 1.0 / kTurnRadius, total = turnLength();
  if (s < kRampLength)
    return 0.5 * k0 * s * s / kRampLength;
  if (s > total - kRampLength)
  {
    const double r = std::max(0.0, total - s);
    return kHalfPi - 0.5 * k0 * r * r / kRampLength;
  }
  return 0.5 * k0 * kRampLength + k0 * (s - kRampLength);
}

Route::Route(uint64_t seed, double length_m)
{
  Rng rng(seed * 0x9e3779b97f4a7c15ULL + 101);
  cruise_ = rng(11.5, 13.5);
  cruise_swing_ = rng(0.5, 1.5);
  swing_wavelength_ = rng(120.0, 200.0);
  swing_phase_ = rng(0.0, 2.0 * M_PI);

  // A left turn from the origin, heading 0: the heading exact, the position by the midpoint rule.
  const double total = turnLength();
  const int n = static_cast<int>(std::ceil(total / kTableStep)) + 1;
  turn_x_.assign(n, 0.0);
  turn_y_.assign(n, 0.0);
  const int sub = 10;
  double x = 0.0, y = 0.0;
  for (int i = 1; i < n; ++i)
  {
    for (int j = 0; j < sub; ++j)
    {
      const double h = kTableStep / sub, mid = ((i - 1) + (j + 0.5) / sub) * kTableStep;
      x += h * std::cos(turnHeading(mid));
      y += h * std::sin(turnHeading(mid));
    }
    turn_x_[i] = x;
    turn_y_[i] = y;
  }
  const double f = turn_x_.back(), l = turn_y_.back();

  Eigen::Vector2d pos(0.0, -kLaneOffset), origin(0.0, 0.0);
  double s = 0.0;
  for (int k = 0;; ++k)
  {
    const Eigen::Vector2d u = direction(k), nrm = leftOf(u);
    const double sign = k % 2 == 0 ? 1.0 : -1.0;  // left, right, left, …: a staircase
    const Eigen::Vector2d crossing = origin + (k == 0 ? rng(60.0, 100.0) : rng(90.0, 140.0)) * u;
    crossings_.push_back(crossing);
    // The turn starts where its end lands in the right lane of the cross street.
    const Eigen::Vector2d turn_start = crossing + (sign * kLaneOffset - f) * u - kLaneOffset * nrm;
    const double straight = (turn_start - pos).dot(u);
    segments_.push_back({ s, straight, false, 0.0, pos, streetHeading(k) });
    s += straight;
    if (s >= length_m)
      break;
    segments_.push_back({ s, total, true, sign, turn_start, streetHeading(k) });
    s += total;
    pos = turn_start + f * u + sign * l * nrm;
    origin = crossing;
  }
  length_ = s;
}

PathPoint Route::at(double s) const
{
  s = std::clamp(s, 0.0, length_);
  auto it = std::upper_bound(segments_.begin(), segments_.end(), s,
                             [](double v, const Segment& g) { return v < g.s0; });
  const Segment& g = *(it == segments_.begin() ? it : it - 1);
  const double d = std::clamp(s - g.s0, 0.0, g.length);
  const Eigen::Vector2d u(std::cos(g.heading), std::sin(g.heading)), nrm = leftOf(u);
  if (!g.turn)
  {
    const Eigen::Vector2d p = g.start + d * u;
    return { p.x(), p.y(), g.heading, 0.0 };
  }
  const double fi = std::min(d / kTableStep, static_cast<double>(turn_x_.size() - 1) - 1e-9);
  const size_t i = static_cast<size_t>(fi);
  const double a = fi - i;
  const double tx = (1 - a) * turn_x_[i] + a * turn_x_[i + 1], ty = (1 - a) * turn_y_[i] + a * turn_y_[i + 1];
  const double th = turnHeading(d);
  const Eigen::Vector2d p = g.start + tx * u + g.sign * ty * nrm;
  return { p.x(), p.y(), g.heading + g.sign * th, g.sign * turnCurvature(d) };
}

double Route::speed(double s, double* dv_ds) const
{
  // Distance to the nearest turn (0 inside one) and its slope along s.
  double dist = 1e9, slope = 0.0;
  for (const Segment& g : segments_)
  {
    if (!g.turn)
      continue;
    const double before = g.s0 - s, after = s - (g.s0 + g.length);
    const double d = std::max({ before, after, 0.0 });
    if (d < dist)
    {
      dist = d;
      slope = d == 0.0 ? 0.0 : (before > 0.0 ? -1.0 : 1.0);
    }
  }
  const double phase = 2.0 * M_PI * s / swing_wavelength_ + swing_phase_;
  const double cruise = cruise_ + cruise_swing_ * std::sin(phase);
  const double cruise_slope = cruise_swing_ * std::cos(phase) * 2.0 * M_PI / swing_wavelength_;
  double dw = 0.0;
  const double w = smoothstep(dist / kBrakeDistance, &dw);
  if (dv_ds)
    *dv_ds = (cruise - kTurnSpeed) * dw * slope / kBrakeDistance + w * cruise_slope;
  return kTurnSpeed + (cruise - kTurnSpeed) * w;
}

std::vector<Box> buildings(const Route& route, uint64_t seed)
{
  Rng rng(seed * 0xbf58476d1ce4e5b9ULL + 7);
  std::vector<Box> boxes;
  const auto& crossings = route.crossings();
  const int streets = static_cast<int>(crossings.size()) + 1;  // and the one past the last crossing
  for (int k = 0; k < streets; ++k)
  {
    const Eigen::Vector2d origin = k == 0 ? Eigen::Vector2d(0.0, 0.0) : crossings[k - 1];
    const Eigen::Vector2d u = direction(k), nrm = leftOf(u);
    std::vector<double> windows;  // along-street positions of the crossings
    if (k > 0)
      windows.push_back(0.0);
    double end = 60.0;
    if (k < static_cast<int>(crossings.size()))
    {
      const double a = (crossings[k] - origin).dot(u);
      windows.push_back(a);
      end = a + 60.0;
    }
    const double begin = k == 0 ? -40.0 : -60.0;
    // A box from along-street [a0, a1] and lateral [l0, l1] (signed, left positive), z [0, h].
    auto add = [&](double a0, double a1, double l0, double l1, double h) {
      const Eigen::Vector2d p = origin + a0 * u + l0 * nrm, q = origin + a1 * u + l1 * nrm;
      boxes.push_back({ Eigen::Vector3d(std::min(p.x(), q.x()), std::min(p.y(), q.y()), 0.0),
                        Eigen::Vector3d(std::max(p.x(), q.x()), std::max(p.y(), q.y()), h) });
    };
    // Where [a, a + w] may go: up to the next crossing's open window.
    auto nextWindow = [&](double a) {
      double next = 1e9;
      for (double c : windows)
        if (c + 14.0 > a)
          next = std::min(next, c - 14.0);
      return next;
    };
    for (double side : { 1.0, -1.0 })
    {
      for (double a = begin; a < end;)
      {
        const double limit = std::min(nextWindow(a), end);
        if (a >= limit - 6.0)
        {
          a = limit + 28.0;  // past the window
          continue;
        }
        const double w = std::min(rng(10.0, 28.0), limit - a);
        if (rng(0.0, 1.0) < 0.25)
        {
          const double front = rng(20.0, 35.0);
          add(a + 1.0, a + w - 1.0, side * front, side * (front + rng(10.0, 20.0)), rng(8.0, kMaxHeight));
        }
        else
        {
          const double front = 6.5 + rng(0.0, 5.0);
          add(a, a + w, side * front, side * (front + rng(8.0, 18.0)), rng(5.0, kMaxHeight));
        }
        a += w;
      }
      // Parked cars along the kerb, none within 16 m of a crossing.
      for (double a = begin; a < end; a += 6.5)
      {
        bool near_crossing = false;
        for (double c : windows)
          near_crossing = near_crossing || std::abs(a - c) < 16.0;
        if (near_crossing || rng(0.0, 1.0) > 0.35)
          continue;
        const double a0 = a + rng(0.0, 1.5);
        add(a0, a0 + 4.5, side * 4.2, side * 6.0, 1.45);
      }
    }
  }
  return boxes;
}

}  // namespace street
}  // namespace hfr_egomotion
