#include "calibration/test_model.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "io/input_error.h"

namespace haulsim::calibration {
namespace {

// Keeps the state of the struck connection (and both wagons' speeds) at every sample.
class ImpactRecorder : public TripObserver {
 public:
  std::vector<double> t, force, deflection, v0, v1;
  void OnSample(const TrainModel&, const TrainState& s, const Workspace& ws) override {
    t.push_back(s.t_s);
    force.push_back(ws.coupler_N[0]);
    deflection.push_back(ws.delta_m[0]);
    v0.push_back(s.v[0]);
    v1.push_back(s.v[1]);
  }
};

// Linear interpolation of (x, y) at q (x increasing; constant beyond the ends).
double Interp(const std::vector<double>& x, const std::vector<double>& y, double q, std::size_t& hint) {
  if (q <= x.front()) return y.front();
  if (q >= x.back()) return y.back();
  while (hint + 1 < x.size() && x[hint + 1] < q) ++hint;
  while (hint > 0 && x[hint] > q) --hint;
  const double w = (q - x[hint]) / (x[hint + 1] - x[hint]);
  return y[hint] + w * (y[hint + 1] - y[hint]);
}

// The rig's cylinders after the test's command at t = 0, Eqs. (2)-(6).
AirBrakeState RigBrakeState(const TrainModel& m, const io::MeasuredTest& test) {
  AirBrakeState st;
  st.cylinders.assign(m.n_vehicles(), CylinderState{});
  st.independent.assign(m.n_vehicles(), BrakePhase{});
  BrakeCommand cmd;
  if (test.application == "emergency") cmd.emergency = true;
  else cmd.reduction_Pa = test.reduction_Pa;
  ApplyBrakeCommand(m.air_brake, m.brake_position_m, cmd, 0.0, st);
  return st;
}

std::string Num(double v) {
  std::ostringstream os;
  os.precision(6);
  os << v;
  return os.str();
}

}  // namespace

TestModel::TestModel(const TrainModel& base, const io::MeasuredTest& test, const std::string& channels,
                     double time_step_s)
    : test_(&test), model_(base) {
  const std::string where = test.meta_path + ": test " + test.id;
  for (std::size_t c = 0; c < test.channels.size(); ++c) {
    const io::MeasuredChannel& ch = test.channels[c];
    const bool use = channels != "histories" ? ch.quantity == io::Quantity::kCouplerForce : true;
    if (!use) continue;
    if (test.type == io::TestType::kImpact && ch.quantity == io::Quantity::kPressure) continue;
    if (test.type == io::TestType::kBrakeRig && ch.quantity != io::Quantity::kPressure) continue;
    UsedChannel u;
    u.channel = c;
    if (ch.noise > 0.0) {
      u.sigma = ch.noise;
    } else {
      const auto [lo, hi] = std::minmax_element(ch.values.begin(), ch.values.end());
      u.sigma = std::max(1e-12, 0.01 * (*hi - *lo));
      u.sigma_assumed = true;
    }
    used_.push_back(u);
  }
  if (used_.empty()) throw io::InputError(where + ": has no channel the " + channels + " residual can use");
  if (test.time_s.empty() || test.time_s.front() < 0.0)
    throw io::InputError(where + ": the time channel must start at or after 0 s (t = 0 is the start of the event)");

  if (channels == "force_deflection") {
    // Eq. (1) against the measured loop: the deflection as measured, its rate from
    // central differences over +-2 ms of the deflection smoothed over +-1 ms (noise
    // would flip the loading/unloading branch otherwise)
    const io::MeasuredChannel* d = test.Find(io::Quantity::kDeflection);
    if (test.type != io::TestType::kImpact || !d)
      throw io::InputError(where + ": residual = \"force_deflection\" needs an impact test with a deflection channel");
    loop_ = true;
    const std::size_t n = test.time_s.size();
    const int w = std::max(1, static_cast<int>(std::lround(1e-3 * test.sample_rate_Hz)));
    std::vector<double> smooth(n);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t a = k >= static_cast<std::size_t>(w) ? k - static_cast<std::size_t>(w) : 0;
      const std::size_t b = std::min(n - 1, k + static_cast<std::size_t>(w));
      double sum = 0.0;
      for (std::size_t j = a; j <= b; ++j) sum += d->values[j];
      smooth[k] = sum / static_cast<double>(b - a + 1);
    }
    loop_delta_ = d->values;
    loop_rate_.assign(n, 0.0);
    for (std::size_t k = 0; k < n; ++k) {
      const std::size_t a = k >= 2 * static_cast<std::size_t>(w) ? k - 2 * static_cast<std::size_t>(w) : 0;
      const std::size_t b = std::min(n - 1, k + 2 * static_cast<std::size_t>(w));
      if (b > a) loop_rate_[k] = (smooth[b] - smooth[a]) / (test.time_s[b] - test.time_s[a]);
    }
    return;
  }
  if (test.type == io::TestType::kImpact) {
    if (model_.n_vehicles() != 2 || test.masses_kg.size() != 2)
      throw io::InputError(where + ": an impact test needs a base scenario of two wagons (it has " +
                           std::to_string(model_.n_vehicles()) + " vehicles)");
    for (std::size_t i = 0; i < 2; ++i) model_.vehicles[i].mass_kg = test.masses_kg[i];
    DeriveArrays(model_);
    model_.initial.speed_mps = {0.0, test.impact_speed_mps};
    model_.driving.mode = DrivingMode::kNone;
    if (time_step_s > 0.0) {
      model_.solver.adaptive = false;
      model_.solver.step_s = time_step_s;
    }
    model_.solver.output_interval_s = model_.solver.step_s;
    model_.solver.max_time_s = test.time_s.back();
    for (const UsedChannel& u : used_) {
      const io::MeasuredChannel& ch = test.channels[u.channel];
      if (ch.quantity == io::Quantity::kSpeed && (ch.vehicle < 0 || ch.vehicle > 1))
        throw io::InputError(where + ": channel " + ch.name + " is the speed of vehicle " + std::to_string(ch.vehicle) +
                             ", but an impact test has vehicles 0 and 1");
    }
    // the record must cover the whole event: the connection back in its slack
    ImpactRecorder rec;
    const TripResult r = RunTrip(model_, &rec);
    if (r.status == TripStatus::kDiverged) throw io::InputError(where + ": the base model does not simulate it: " + r.message);
    double peak = 0.0;
    for (double f : rec.force) peak = std::max(peak, std::abs(f));
    if (peak > 0.0 && std::abs(rec.force.back()) > 0.02 * peak)
      throw io::InputError(where + ": the test is shorter than the simulated event: at its last sample (t = " +
                           Num(test.time_s.back()) + " s) the base model still has a coupler force of " +
                           Num(rec.force.back() / 1000.0) + " kN (peak " + Num(peak / 1000.0) +
                           " kN); record until the wagons separate");
  } else {
    if (static_cast<int>(model_.n_vehicles()) != test.cars)
      throw io::InputError(where + ": the rig has " + std::to_string(test.cars) + " cars but the base scenario has " +
                           std::to_string(model_.n_vehicles()) + " vehicles");
    for (const UsedChannel& u : used_) {
      const io::MeasuredChannel& ch = test.channels[u.channel];
      if (ch.vehicle < 0 || ch.vehicle >= test.cars)
        throw io::InputError(where + ": channel " + ch.name + " names vehicle " + std::to_string(ch.vehicle) +
                             ", outside the rig (0 to " + std::to_string(test.cars - 1) + ")");
    }
    // the record must cover the rise of every instrumented car (its delay and about
    // three time constants of Eq. (6))
    const AirBrakeState st = RigBrakeState(model_, test);
    for (const UsedChannel& u : used_) {
      const CylinderState& cyl = st.cylinders[static_cast<std::size_t>(test.channels[u.channel].vehicle)];
      const double needed = cyl.delay_s + (cyl.beta > 0.0 ? 3.0 / cyl.beta : 0.0);
      if (test.time_s.back() < needed)
        throw io::InputError(where + ": the test is shorter than the simulated event: it ends at " +
                             Num(test.time_s.back()) + " s, but the base model's cylinder of vehicle " +
                             std::to_string(test.channels[u.channel].vehicle) + " needs about " + Num(needed) +
                             " s (its delay plus three time constants) to reach its maximum");
    }
  }
}

bool TestModel::Predict(const TrainModel& m, std::vector<double>& out, std::string* why) const {
  const io::MeasuredTest& test = *test_;
  const std::size_t n = test.time_s.size();
  out.assign(used_.size() * n, 0.0);
  if (loop_) {
    // the connection's own characteristic, Eq. (1), at the measured states
    for (std::size_t k = 0; k < n; ++k) out[k] = EvaluateConnection(m.connections[0], loop_delta_[k], loop_rate_[k]).F_N;
    return true;
  }
  if (test.type == io::TestType::kImpact) {
    ImpactRecorder rec;
    const TripResult r = RunTrip(m, &rec);
    if (r.status == TripStatus::kDiverged || rec.t.size() < 2) {
      if (why) *why = r.message.empty() ? "no samples" : r.message;
      return false;
    }
    for (std::size_t u = 0; u < used_.size(); ++u) {
      const io::MeasuredChannel& ch = test.channels[used_[u].channel];
      const std::vector<double>& y = ch.quantity == io::Quantity::kCouplerForce ? rec.force
                                     : ch.quantity == io::Quantity::kDeflection ? rec.deflection
                                     : ch.vehicle == 0                          ? rec.v0
                                                                                : rec.v1;
      std::size_t hint = 0;
      for (std::size_t k = 0; k < n; ++k) out[u * n + k] = Interp(rec.t, y, test.time_s[k], hint);
    }
    return true;
  }
  // brake rig: Eqs. (2)-(6) for the standing train
  const AirBrakeState st = RigBrakeState(m, test);
  for (std::size_t u = 0; u < used_.size(); ++u) {
    const CylinderState& cyl = st.cylinders[static_cast<std::size_t>(test.channels[used_[u].channel].vehicle)];
    for (std::size_t k = 0; k < n; ++k) out[u * n + k] = CylinderPressure(m.air_brake.curves, cyl, test.time_s[k]);
  }
  for (double v : out)
    if (!std::isfinite(v)) {
      if (why) *why = "a pressure is not finite";
      return false;
    }
  return true;
}

}  // namespace haulsim::calibration
