// The model side of one measured test: the train the test had, simulated with the
// engine, and its predictions of the measured channels at the measured times.
//
// Impact tests (Sec. 3.2 and Fig. 5 of [Wu2014]): two wagons, the rear one running
// into the standing front one; the whole trip is simulated by RunTrip with a fixed
// step, and the coupler force and deflection of the connection (and the wagon speeds)
// are read at every measured sample. Brake-rig tests (Sec. 3.3 and Fig. 6): a standing
// train; the cylinder pressures follow from the air-brake model alone, Eqs. (2)-(6)
// (ApplyBrakeCommand and CylinderPressure, exactly what a trip evaluates), since a
// rig does not move.
#pragma once

#include <string>
#include <vector>

#include "engine/simulation.h"
#include "engine/train_model.h"
#include "io/measured.h"

namespace haulsim::calibration {

// One channel the residual uses: its index in the test and its noise scale.
struct UsedChannel {
  std::size_t channel = 0;   // index into MeasuredTest::channels
  double sigma = 1.0;        // SI; the metadata's noise, or 1 % of the channel's range if not given
  bool sigma_assumed = false;
};

class TestModel {
 public:
  // `base`: the model the calibration starts from (base scenario with the fixed
  // values). `channels`: "histories" (every force, deflection, speed or pressure
  // channel), "force" (the coupler force only) or "force_deflection" (the force from
  // Eq. (1) at the measured deflection and deflection rate, no simulation). Throws io::InputError when the test
  // does not fit the model (wrong type, wagon count, a test shorter than the event).
  TestModel(const TrainModel& base, const io::MeasuredTest& test, const std::string& channels, double time_step_s);
  // time_step_s <= 0: the base scenario's adaptive integration

  const io::MeasuredTest& test() const { return *test_; }
  const std::vector<UsedChannel>& used() const { return used_; }
  std::size_t residual_count() const { return used_.size() * test_->time_s.size(); }
  // The model of this test: `base` with the test's masses, speeds and durations.
  const TrainModel& model() const { return model_; }

  // Predictions of every used channel at every measured time, channel-major, for a
  // model made from model() with the fitted values set. False (with a reason) if
  // the simulation fails.
  bool Predict(const TrainModel& m, std::vector<double>& out, std::string* why = nullptr) const;

 private:
  const io::MeasuredTest* test_;
  TrainModel model_;
  std::vector<UsedChannel> used_;
  // force_deflection: the measured deflection and its smoothed rate, per sample
  bool loop_ = false;
  std::vector<double> loop_delta_, loop_rate_;
};

}  // namespace haulsim::calibration
