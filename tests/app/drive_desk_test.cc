// Tests of the driver's desk of `haulsim drive` without a screen: notches and the
// traction / dynamic-brake interlock, the brake-valve positions, key scripts (and
// their error messages) and the wall-clock pacer.
#include "app/drive_desk.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "io/input_error.h"

namespace haulsim::app {
namespace {

TEST(DriverDesk, NotchesAreEighthsAndTheHandleIsShared) {
  DriverDesk d{AirBrakeCurves{}};
  EXPECT_EQ(d.controls(), Controls{});
  for (int k = 0; k < 10; ++k) d.Apply(DeskAction::kThrottleUp);
  EXPECT_EQ(d.throttle_notch(), 8);
  EXPECT_DOUBLE_EQ(d.controls().traction, 1.0);
  EXPECT_NE(d.Apply(DeskAction::kDynamicBrakeUp), "");  // refused: throttle open
  EXPECT_EQ(d.dynamic_brake_notch(), 0);
  for (int k = 0; k < 5; ++k) d.Apply(DeskAction::kThrottleDown);
  EXPECT_DOUBLE_EQ(d.controls().traction, 3.0 / 8.0);
  for (int k = 0; k < 3; ++k) d.Apply(DeskAction::kThrottleDown);
  EXPECT_EQ(d.Apply(DeskAction::kDynamicBrakeUp), "");
  EXPECT_DOUBLE_EQ(d.controls().dynamic_brake, 1.0 / 8.0);
  EXPECT_NE(d.Apply(DeskAction::kThrottleUp), "");  // refused: dynamic brake on
  EXPECT_EQ(d.controls().traction, 0.0);
}

TEST(DriverDesk, BrakeValvePositions) {
  const AirBrakeCurves c;
  DriverDesk d{c};
  EXPECT_EQ(d.BrakeValveName(), "release");
  d.Apply(DeskAction::kMinimumService);
  EXPECT_EQ(d.controls().brake.reduction_Pa, c.min_service_reduction_Pa);
  EXPECT_EQ(d.BrakeValveName(), "minimum service");
  d.Apply(DeskAction::kFurtherReduction);
  EXPECT_DOUBLE_EQ(d.controls().brake.reduction_Pa, c.min_service_reduction_Pa + DriverDesk::kFurtherReduction_Pa);
  for (int k = 0; k < 20; ++k) d.Apply(DeskAction::kFurtherReduction);
  EXPECT_EQ(d.controls().brake.reduction_Pa, c.full_service_reduction_Pa);
  EXPECT_EQ(d.BrakeValveName(), "full service");
  EXPECT_NE(d.Apply(DeskAction::kMinimumService), "");  // no graduated release
  d.Apply(DeskAction::kRelease);
  EXPECT_EQ(d.controls().brake, BrakeCommand{});
  d.Apply(DeskAction::kFullService);
  EXPECT_EQ(d.controls().brake.reduction_Pa, c.full_service_reduction_Pa);
  d.Apply(DeskAction::kThrottleUp);
  d.Apply(DeskAction::kEmergency);
  EXPECT_TRUE(d.controls().brake.emergency);
  EXPECT_EQ(d.controls().traction, 0.0);  // power drops in an emergency
  EXPECT_NE(d.Apply(DeskAction::kThrottleUp), "");
  EXPECT_NE(d.Apply(DeskAction::kFullService), "");
  d.Apply(DeskAction::kRelease);
  EXPECT_FALSE(d.controls().brake.emergency);
  d.Apply(DeskAction::kIndependentUp);
  d.Apply(DeskAction::kIndependentUp);
  EXPECT_DOUBLE_EQ(d.controls().brake.independent, 0.5);
  d.Apply(DeskAction::kIndependentDown);
  EXPECT_DOUBLE_EQ(d.controls().brake.independent, 0.25);
  // every state the desk can reach is a valid schedule entry
  EXPECT_EQ(ValidateBrakeCommand(c, d.controls().brake), "");
}

TEST(DriverDesk, EveryKeyIsFoundByKeyAndName) {
  for (const KeyBinding& b : KeyMap()) {
    ASSERT_EQ(FindKey(b.key), &b);
    ASSERT_EQ(FindKeyName(b.name), &b);
  }
  EXPECT_EQ(FindKey('?'), nullptr);
  EXPECT_EQ(FindKeyName("warp"), nullptr);
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(KeyScript, ReadsTimesKeysNamesAndComments) {
  const std::string p = WriteTemp("keys_ok.txt", "# demo\n0 w w  # two notches\n\n12.5 throttle_down\n12.5 e\n60 q\n");
  const std::vector<ScriptKey> k = ReadKeyScript(p);
  ASSERT_EQ(k.size(), 5u);
  EXPECT_EQ(k[0].action, DeskAction::kThrottleUp);
  EXPECT_EQ(k[1].line, 2);
  EXPECT_EQ(k[2].action, DeskAction::kThrottleDown);
  EXPECT_DOUBLE_EQ(k[2].t_s, 12.5);
  EXPECT_EQ(k[3].action, DeskAction::kDynamicBrakeUp);
  EXPECT_EQ(k[4].action, DeskAction::kQuit);
}

void ExpectError(const std::string& text, const std::string& part) {
  const std::string p = WriteTemp("keys_bad.txt", text);
  try {
    ReadKeyScript(p);
    FAIL() << "no error for: " << text;
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(p), std::string::npos) << e.what();
  }
}

TEST(KeyScript, BadLinesNameFileLineAndValue) {
  ExpectError("0 w\n5 z\n", ":2: key 'z' is not in the key map; allowed: w (throttle_up)");
  ExpectError("ten w\n", ":1: time 'ten' is not a number");
  ExpectError("-1 w\n", ":1: time '-1'");
  ExpectError("10 w\n5 s\n", ":2: time 5 s is before the previous line's");
  ExpectError("10\n", ":1: time 10 has no key");
  ExpectError("10 p\n", "a pause is nothing");
  EXPECT_THROW(ReadKeyScript(testing::TempDir() + "no_such_keys.txt"), io::InputError);
}

TEST(Pacer, SleepsWhenAheadAndSaysWhenBehind) {
  using C = Pacer::Clock;
  const C::time_point t0{};
  Pacer p(10.0);
  p.Anchor(0.0, t0);
  // 5 simulated seconds at x10 are due half a wall second in
  EXPECT_EQ(p.Due(5.0, t0), t0 + std::chrono::milliseconds(500));
  EXPECT_FALSE(p.behind());
  // the machine reached 5 s only at 2 s wall: behind, and the lag is not made up
  const C::time_point late = t0 + std::chrono::seconds(2);
  EXPECT_EQ(p.Due(5.0, late), late);
  EXPECT_TRUE(p.behind());
  EXPECT_EQ(p.Due(6.0, late), late + std::chrono::milliseconds(100));
  // in step again for longer than the hold: no longer behind
  EXPECT_EQ(p.Due(35.0, late + std::chrono::seconds(3)), late + std::chrono::seconds(3));
  EXPECT_FALSE(p.behind());
  // max: never waits
  Pacer fast(0.0);
  fast.Anchor(0.0, t0);
  EXPECT_EQ(fast.Due(1e6, t0), t0);
}

}  // namespace
}  // namespace haulsim::app
