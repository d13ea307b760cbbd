#include "engine/route.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/units.h"

namespace haulsim {

Route::Route() : d_(std::make_shared<const Data>()) {}

Route::Route(std::vector<RoutePoint> points) {
  auto d = std::make_shared<Data>();
  d->points = std::move(points);
  d->grade.assign(d->points.size(), 0.0);
  for (std::size_t i = 0; i + 1 < d->points.size(); ++i) {
    const double ds = d->points[i + 1].position_m - d->points[i].position_m;
    d->grade[i] = ds > 0.0 ? (d->points[i + 1].elevation_m - d->points[i].elevation_m) / ds : 0.0;
  }
  d->track.resize(d->points.size());
  for (std::size_t i = 0; i < d->points.size(); ++i) {
    const double R = d->points[i].curve_radius_m;
    // the ratio of CurvingResistance, w_r = 600 / R N/kN, divided once here instead of
    // at every force evaluation (the same operations: bit-identical forces)
    d->track[i] = Track{d->grade[i], R, R > 0.0 ? units::NPerKnToRatio(600.0 / R) : 0.0};
  }
  d_ = std::move(d);
}

std::size_t Route::Segment(double s) const {
  auto it = std::upper_bound(d_->points.begin(), d_->points.end(), s,
                             [](double v, const RoutePoint& p) { return v < p.position_m; });
  std::size_t i = static_cast<std::size_t>(it - d_->points.begin());
  i = i == 0 ? 0 : i - 1;
  return std::min(i, d_->points.size() - 1);
}

std::size_t Route::SegmentNear(double s, std::size_t& hint) const {
  std::size_t i = std::min(hint, d_->points.size() - 1);
  // walk a few rows from the hint, else fall back to bisection
  for (int k = 0; k < 4; ++k) {
    if (s < d_->points[i].position_m) {
      if (i == 0) break;
      --i;
    } else if (i + 1 < d_->points.size() && s >= d_->points[i + 1].position_m) {
      ++i;
    } else {
      hint = i;
      return i;
    }
  }
  hint = Segment(s);
  return hint;
}

double Route::Elevation(double s) const {
  if (s <= start_m()) return d_->points.front().elevation_m;
  if (s >= end_m()) return d_->points.back().elevation_m;
  const std::size_t i = Segment(s);
  return d_->points[i].elevation_m + d_->grade[i] * (s - d_->points[i].position_m);
}

double Route::Grade(double s) const {
  if (s < start_m() || s >= end_m()) return 0.0;
  return d_->grade[Segment(s)];
}

double Route::CurveRadius(double s) const {
  if (s < start_m() || s >= end_m()) return 0.0;
  return d_->points[Segment(s)].curve_radius_m;
}

double Route::SpeedLimit(double s) const { return d_->points[Segment(s)].speed_limit_mps; }

double Route::MinSpeedLimit(double a, double b) const {
  if (b < a) std::swap(a, b);
  std::size_t i = Segment(a);
  const std::size_t j = Segment(b);
  double v = std::numeric_limits<double>::infinity();
  for (; i <= j; ++i) v = std::min(v, d_->points[i].speed_limit_mps);
  return v;
}

std::string Route::Validate() const {
  std::ostringstream os;
  if (d_->points.size() < 2) return "a route needs at least 2 rows";
  for (std::size_t i = 0; i < d_->points.size(); ++i) {
    const RoutePoint& p = d_->points[i];
    if (!std::isfinite(p.position_m) || !std::isfinite(p.elevation_m) || !std::isfinite(p.curve_radius_m) ||
        !std::isfinite(p.speed_limit_mps)) {
      os << "row " << i + 1 << ": values must be finite numbers";
      return os.str();
    }
    if (i > 0 && !(p.position_m > d_->points[i - 1].position_m)) {
      os << "row " << i + 1 << ": position " << p.position_m << " m does not increase (previous row "
         << d_->points[i - 1].position_m << " m); positions must increase strictly";
      return os.str();
    }
    if (p.curve_radius_m < 0.0) {
      os << "row " << i + 1 << ": curve radius " << p.curve_radius_m << " m (allowed: 0 for tangent, or > 0)";
      return os.str();
    }
    if (!(p.speed_limit_mps > 0.0)) {
      os << "row " << i + 1 << ": speed limit " << p.speed_limit_mps * 3.6 << " km/h (allowed: > 0)";
      return os.str();
    }
  }
  return {};
}

}  // namespace haulsim
