/// @file street.h
/// @brief The rendered street (`render_sequence --scene street --trajectory car`): a route of
/// straight streets joined by 90° turns at crossings, alternately left and right, the car's
/// path and speed along it, and the buildings and parked cars that line the streets.
///
/// Geometry (odom, REP 103: x forward at the start, y left, z up; metres):
/// - Every street is 14 m between the kerbs; the car keeps to the right lane, 1.75 m right of
///   the centre line. Crossings lie 90–140 m apart (the first 60–100 m from the start).
/// - A turn is a circle of 11 m radius between two 5 m clothoid ramps; the car slows to 5.5 m/s
///   for it (a yaw rate of 0.5 rad/s, 28.6°/s) and cruises at 10–15 m/s between turns,
///   braking and accelerating over 45 m (at most about 3 m/s²).
/// - Buildings 5–24 m high line both sides from 6.5–11.5 m off the centre line (facades 4.75–
///   13.25 m from the camera), in blocks 10–28 m wide; a quarter of the lots are gaps with a
///   building 20–35 m back. Parked cars (4.5 × 1.8 × 1.5 m) stand along both kerbs. Nothing is
///   built within 14 m of a crossing's centre, so the cross streets are open.
/// - The streets run 60 m on past each crossing, so the view ahead ends in facades, not in sky.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace hfr_egomotion
{
namespace street
{
constexpr double kLaneOffset = 1.75;  ///< the car's lane: right of the centre line, m
constexpr double kTurnRadius = 11.0;
constexpr double kRampLength = 5.0;
constexpr double kTurnSpeed = 5.5;
constexpr double kBrakeDistance = 45.0;
constexpr double kMaxHeight = 24.0;  ///< of any building, m

struct PathPoint
{
  double x, y, yaw;
  double curvature;  ///< 1/m, positive to the left
};

/// The car's route: deterministic for a seed, at least `length_m` long.
class Route
{
public:
  Route(uint64_t seed, double length_m);
  /// Pose on the path at arc length s (clamped to [0, length]).
  PathPoint at(double s) const;
  /// Speed (m/s) at arc length s, and its derivative along the path (1/s).
  double speed(double s, double* dv_ds = nullptr) const;
  double length() const { return length_; }
  /// Crossing centres, in order; the route starts on the first street at (0, −kLaneOffset).
  const std::vector<Eigen::Vector2d>& crossings() const { return crossings_; }
  /// Street k runs from corner k (the start for k = 0) to crossing k, with heading
  /// `streetHeading(k)` (0 or π/2).
  double streetHeading(int k) const { return (k % 2) * 0.5 * M_PI; }

private:
  struct Segment
  {
    double s0, length;
    bool turn;
    double sign;            // +1 left, −1 right (turns)
    Eigen::Vector2d start;  // position at s0
    double heading;         // at s0
  };
  std::vector<Segment> segments_;
  std::vector<Eigen::Vector2d> crossings_;
  std::vector<double> turn_x_, turn_y_;  // a left turn from the origin, every 0.01 m
  double length_ = 0.0;
  double cruise_ = 12.0, cruise_swing_ = 1.0, swing_wavelength_ = 150.0, swing_phase_ = 0.0;
  double turnCurvature(double s) const;
  double turnHeading(double s) const;
  double turnLength() const;
};

struct Box
{
  Eigen::Vector3d lo, hi;
};

/// The buildings and parked cars along the route's streets (boxes on the ground).
std::vector<Box> buildings(const Route& route, uint64_t seed);

}  // namespace street
}  // namespace hfr_egomotion
