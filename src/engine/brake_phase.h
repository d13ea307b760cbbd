// The phases of a cylinder's pressure (air_brake.h), on their own: plain records that
// the four-at-a-time kernels (connection_kernel.h) read without the rest of the air
// brake.
#pragma once

namespace haulsim {

// One phase of a cylinder's pressure history: from p0 at t0 towards target at rate
// beta; emergency phases have the first stage.
struct BrakePhase {
  double t0 = 0.0, p0 = 0.0, target = 0.0, beta = 0.0;
  bool emergency = false;
  // emergency: the pressure at the end of the first stage, which PhasePressure
  // computes when it is not set (AddPhase sets it once for the phase)
  bool has_first_stage_end = false;
  double first_stage_end_Pa = 0.0;
};

// Per-vehicle brake state (in TrainState): the phases in order of their start
// times; the pressure at t follows the last phase that has started. A command whose
// wave reaches the vehicle after a later one's (slower wave) is superseded.
struct CylinderState {
  static constexpr int kMaxPhases = 4;
  BrakePhase phases[kMaxPhases];
  int count = 0;
  double delay_s = 0.0;  // t_di of the last command (from the command time)
  double beta = 0.0;     // beta_i of the last command
  int k = 0;             // k_i of the last command
};

}  // namespace haulsim
