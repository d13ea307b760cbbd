// Track description along the route: elevation (piecewise linear, so grade is
// piecewise constant and gravity work equals the change of m g z exactly), curve
// radius and speed limit (both piecewise constant, each row's value holding until the
// next row's position).
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace haulsim {

struct RoutePoint {
  double position_m = 0.0;
  double elevation_m = 0.0;
  double curve_radius_m = 0.0;  // <= 0: tangent
  double speed_limit_mps = 0.0;
};

// Immutable once built; copies share one read-only table (a sweep's runs all read
// the route that was loaded once).
class Route {
 public:
  Route();
  explicit Route(std::vector<RoutePoint> points);

  const std::vector<RoutePoint>& points() const { return d_->points; }
  double start_m() const { return d_->points.front().position_m; }
  double end_m() const { return d_->points.back().position_m; }
  double length_m() const { return end_m() - start_m(); }

  // Queries at position s (clamped to the route; beyond the ends the track is level
  // and keeps the end values).
  double Elevation(double s_m) const;
  double Grade(double s_m) const;        // dz/ds of the segment containing s
  double CurveRadius(double s_m) const;  // of the segment containing s
  double SpeedLimit(double s_m) const;
  // Lowest speed limit over [a, b].
  double MinSpeedLimit(double a_m, double b_m) const;
  // Index of the segment [p_i, p_{i+1}) containing s.
  std::size_t Segment(double s_m) const;
  // Grade and curvature of one segment, for the force evaluation.
  struct Track {
    double grade = 0.0;
    double curve_radius_m = 0.0;
    double curving_ratio = 0.0;  // w_r / 1000 = (600 / R) / 1000 (0 on tangent track), as in CurvingResistance
  };
  // The route's tables as plain pointers, for a loop over many vehicles that holds
  // them in registers (the compiler cannot hoist them out of a loop whose stores might
  // alias them).
  struct TrackTable {
    const Route* route;
    const RoutePoint* points;
    const Track* track;
    std::size_t n;
    double start_m, end_m;
    // Segment(s) walking from a previous answer: O(1) for a vehicle moving along; the
    // common case, s still in the hinted segment, is inline.
    std::size_t Segment(double s_m, std::size_t& hint) const {
      const std::size_t i = hint;
      if (i + 1 < n && s_m >= points[i].position_m && s_m < points[i + 1].position_m) return i;
      return route->SegmentNear(s_m, hint);
    }
    // The track of segment seg at s: level and tangent off the route.
    const Track& At(std::size_t seg, double s_m) const {
      static constexpr Track kOffRoute{};
      return s_m < start_m || s_m >= end_m ? kOffRoute : track[seg];
    }
  };
  TrackTable Tables() const {
    return {this, d_->points.data(), d_->track.data(), d_->points.size(), start_m(), end_m()};
  }
  // Segment(s) walking from a previous answer (TrackTable::Segment).
  std::size_t Segment(double s_m, std::size_t& hint) const { return Tables().Segment(s_m, hint); }
  // Segment queries (for use with Segment(s, hint)); beyond the route ends the
  // track is level and tangent.
  double GradeIn(std::size_t seg, double s_m) const {
    return s_m < start_m() || s_m >= end_m() ? 0.0 : d_->grade[seg];
  }
  double CurveRadiusIn(std::size_t seg, double s_m) const {
    return s_m < start_m() || s_m >= end_m() ? 0.0 : d_->points[seg].curve_radius_m;
  }
  double SpeedLimitIn(std::size_t seg) const { return d_->points[seg].speed_limit_mps; }

  // "" if usable; else which row is wrong and why.
  std::string Validate() const;

 private:
  struct Data {
    std::vector<RoutePoint> points;
    std::vector<double> grade;  // per segment
    std::vector<Track> track;   // per segment: grade and curvature
  };
  std::size_t SegmentNear(double s_m, std::size_t& hint) const;
  std::shared_ptr<const Data> d_;
};

}  // namespace haulsim
