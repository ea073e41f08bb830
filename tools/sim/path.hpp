// Path geometry: a polyline of waypoints with circular-arc corners, parametrised by the distance
// walked along it. Every piece is a line or an arc, so position and heading are exact closed forms.
#pragma once

#include <string>
#include <vector>

#include "base/types.hpp"
#include "tools/sim/sim.hpp"

namespace hips::sim {

class Path {
 public:
  /// Builds the pieces. Corners are rounded with `radius` (reduced where the legs are too short);
  /// a waypoint with spin_deg != 0 is a sharp corner (the walker turns on the spot there). A
  /// reversal (|turn| > 179 deg) without a spin is an error. False with *err naming the waypoint.
  bool build(const std::vector<Waypoint>& wps, double radius, std::string* err);

  double length() const { return length_; }
  /// Position and heading (path tangent, rad) at distance d (clamped to [0, length]). At a sharp
  /// corner (distance exactly at the corner) the outgoing heading is returned.
  void eval(double d, Vec2* p, double* heading) const;
  /// Distance at which the walker passes waypoint i (the arc midpoint of a rounded corner).
  double waypoint_distance(std::size_t i) const { return wp_dist_[i]; }
  /// Heading before / after waypoint i (equal unless it is a corner).
  double heading_in(std::size_t i) const { return wp_heading_in_[i]; }
  double heading_out(std::size_t i) const { return wp_heading_out_[i]; }

 private:
  struct Piece {
    double d0 = 0.0;  ///< distance at the start of the piece
    double len = 0.0;
    Vec2 a = Vec2::Zero();  ///< start point
    double h0 = 0.0;        ///< heading at the start
    double kappa = 0.0;     ///< curvature (1/m, + = left turn); 0 = straight
  };
  void add_line(const Vec2& a, const Vec2& b);
  void add_arc(const Vec2& a, double h0, double kappa, double len);
  std::vector<Piece> pieces_;
  std::vector<double> wp_dist_, wp_heading_in_, wp_heading_out_;
  double length_ = 0.0;
};

}  // namespace hips::sim
