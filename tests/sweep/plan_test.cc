// Run plans (src/sweep/plan.cc): a sweep over per-vehicle and per-connection values
// builds the same model, and so gives the same trip, as the equivalent hand-written
// scenario read by the scenario reader; and a study is checked before its first run.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "engine/simulation.h"
#include "io/hdf5_file.h"
#include "io/input_error.h"
#include "io/scenario.h"
#include "io/study.h"
#include "sweep/sweep.h"

namespace haulsim::sweep {
namespace {
namespace fs = std::filesystem;

const std::string kSrc = HAULSIM_SOURCE_DIR;

class PlanTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/haulsim_plan_test.XXXXXX";
    dir_ = mkdtemp(tmpl);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(dir_);
  }
  std::string Write(const std::string& name, const std::string& text) {
    const std::string p = dir_ + "/" + name;
    std::ofstream(p) << text;
    return p;
  }
  std::string dir_;
};

std::string Exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Per-vehicle masses, a per-connection preload and draft share, and a whole-train
// slack on a three-wagon impact (two connections).
const char* kStudy = R"(scenario = "base.toml"
seed = 11
design = "monte_carlo"
samples = 4
outputs = ["max_buff_force", "max_draft_force", "max_abs_acceleration", "kinetic", "draft_gear"]
[[parameter]]
path = "vehicle_types.C70.mass_t"
per = "vehicle"
min = 80.0
max = 100.0
[[parameter]]
path = "draft_gears.MT2.buff.preload_kN"
per = "connection"
min = 120.0
max = 280.0
[[parameter]]
path = "draft_gears.MT2.slack_draft_fraction"
per = "connection"
min = 0.2
max = 0.8
[[parameter]]
path = "draft_gears.MT2.slack_mm"
min = 5.0
max = 25.0
)";

std::string Base() {
  return "include = [\"" + kSrc + "/data/vehicles/chinese_heavy_haul.toml\"]\n" +
         "[consist]\nlayout = \"3*C70\"\n[connection]\ndraft_gear = \"MT2\"\n"
         "[route]\nfile = \"" + kSrc + "/studies/impact/tangent.csv\"\n"
         "[initial]\nvehicle_speeds_kmh = [0.0, 0.0, 7.0]\nfront_position_m = 300.0\n"
         "[driving]\nmode = \"none\"\n"
         "[solver]\nstep_s = 0.0005\noutput_interval_s = 0.01\nmax_time_s = 2.0\n";
}

// The same train written out by hand: one vehicle type and one draft gear per element,
// with the values run k drew.
std::string HandWritten(const TrainModel& m) {
  std::ostringstream os;
  os << Base();
  std::string layout;
  for (std::size_t i = 0; i < m.n_vehicles(); ++i) {
    os << "[vehicle_types.V" << i << "]\nkind = \"wagon\"\nmass_t = " << Exact(m.vehicles[i].mass_kg / 1000.0)
       << "\nlength_m = 13.976\n";
    layout += (i ? "+" : "") + std::string("V") + std::to_string(i);
  }
  os << "[draft_gears.G]\nslack_mm = " << Exact(m.connections[0].slack_m * 1000.0)
     << "\nslack_draft_fraction = " << Exact(m.connections[0].slack_draft_fraction)
     << "\n[draft_gears.G.buff]\npreload_kN = " << Exact(m.connections[0].buff.preload_N / 1000.0) << "\n";
  std::string text = os.str();
  text.replace(text.find("layout = \"3*C70\""), 16, "layout = \"" + layout + "\"");
  text.replace(text.find("draft_gear = \"MT2\""), 18, "draft_gear = \"G\"");
  return text;
}

TEST_F(PlanTest, PerElementValuesEqualTheHandWrittenScenario) {
  Write("base.toml", Base());
  const RunPlan plan = MakePlan(io::LoadStudy(Write("study.toml", kStudy)));
  ASSERT_EQ(plan.rows, 4u);
  for (std::size_t k = 0; k < plan.rows; ++k) {
    SCOPED_TRACE("run " + std::to_string(k));
    std::vector<double> means;
    const TrainModel m = BuildRunModel(plan, k, &means);
    // the draws differ per element, and the design holds their mean
    EXPECT_NE(m.vehicles[0].mass_kg, m.vehicles[1].mass_kg);
    EXPECT_NE(m.connections[0].buff.preload_N, m.connections[1].buff.preload_N);
    EXPECT_DOUBLE_EQ(means[0], (m.mass_kg[0] + m.mass_kg[1] + m.mass_kg[2]) / 3000.0);
    EXPECT_EQ(means[0], plan.values[k * plan.P()]);
    // both connections got the run's whole-train slack, each split by its own share
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_EQ(m.connections[c].slack_m, plan.values[k * plan.P() + 3] / 1000.0);
      EXPECT_DOUBLE_EQ(m.connections[c].draft.slack_m + m.connections[c].buff.slack_m, m.connections[c].slack_m);
      EXPECT_DOUBLE_EQ(m.connections[c].draft.slack_m, m.connections[c].slack_m * m.connections[c].slack_draft_fraction);
    }
    // hand-written, one element at a time: only connection 0's gear can be written for
    // a whole scenario, so compare on a model whose connection 1 equals connection 0
    TrainModel same = m;
    same.connections[1] = same.connections[0];
    DeriveArrays(same);  // a record set by hand takes effect after DeriveArrays
    const io::Scenario hand = io::LoadScenarioText(HandWritten(same), dir_ + "/hand.toml");
    ASSERT_EQ(hand.model.n_vehicles(), 3u);
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_EQ(hand.model.mass_kg[i], same.mass_kg[i]);
      EXPECT_EQ(hand.model.inertia_kg[i], same.inertia_kg[i]);
    }
    for (std::size_t c = 0; c < 2; ++c) {
      EXPECT_EQ(hand.model.connections[c].draft.slack_m, same.connections[c].draft.slack_m);
      EXPECT_EQ(hand.model.connections[c].buff.slack_m, same.connections[c].buff.slack_m);
      EXPECT_EQ(hand.model.connections[c].buff.preload_N, same.connections[c].buff.preload_N);
    }
    const TripResult a = RunTrip(same), b = RunTrip(hand.model);
    EXPECT_EQ(a.summary.max_buff_force_N, b.summary.max_buff_force_N);
    EXPECT_EQ(a.summary.max_draft_force_N, b.summary.max_draft_force_N);
    EXPECT_EQ(a.summary.max_abs_acceleration_mps2, b.summary.max_abs_acceleration_mps2);
    EXPECT_EQ(a.energy.kinetic, b.energy.kinetic);
    EXPECT_EQ(a.energy.draft_gear, b.energy.draft_gear);
    // and the run itself (different connection 1) differs from that, so the
    // per-connection draws reach the trip
    const TripResult r = RunTrip(m);
    EXPECT_NE(r.summary.max_buff_force_N, a.summary.max_buff_force_N);
  }
}

TEST_F(PlanTest, BuildingARunTouchesNoFile) {
  Write("base.toml", Base());
  const RunPlan plan = MakePlan(io::LoadStudy(Write("study.toml", kStudy)));
  fs::remove(dir_ + "/base.toml");  // the route and base are read once, into the plan
  const TrainModel m = BuildRunModel(plan, 2);
  EXPECT_EQ(m.n_vehicles(), 3u);
  EXPECT_EQ(m.route.points().data(), plan.nominal[0].route.points().data()) << "the route is shared, not copied";
}

// The study check before any run: the message names the study, the parameter, the
// value and the allowed range.
std::string Refusal(const std::string& dir, const std::string& param) {
  std::ofstream(dir + "/base.toml") << Base();
  std::ofstream(dir + "/bad.toml") << "scenario = \"base.toml\"\nsamples = 4\n[[parameter]]\n" + param;
  try {
    MakePlan(io::LoadStudy(dir + "/bad.toml"));
  } catch (const io::InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST_F(PlanTest, StudiesOutsideTheTableAreRefusedBeforeAnyRun) {
  std::string e = Refusal(dir_, "path = \"vehicle_types.C70.mass_t\"\nper = \"vehicle\"\nmin = -10.0\nmax = 100.0\n");
  EXPECT_NE(e.find("bad.toml:3: parameter[1] vehicle_types.C70.mass_t"), std::string::npos) << e;
  EXPECT_NE(e.find("min = -10"), std::string::npos) << e;
  EXPECT_NE(e.find("(0, 1000] t"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"draft_gears.MT2.slack_mm\"\nmin = -5.0\nmax = 25.0\n");
  EXPECT_NE(e.find("min = -5 is not allowed"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 200] mm"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"draft_gears.MT2.slack_mm\"\ndistribution = \"normal\"\nmean = 10.0\nstd = 2.0\n");
  EXPECT_NE(e.find("truncated_normal"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"draft_gears.MT2.slack_draft_fraction\"\nper = \"connection\"\nmin = 0.2\nmax = 1.3\n");
  EXPECT_NE(e.find("max = 1.3 is not allowed"), std::string::npos) << e;
  EXPECT_NE(e.find("[0, 1]"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"air_brake.dp_delay_s\"\nper = \"connection\"\nmin = 0.0\nmax = 2.0\n");
  EXPECT_NE(e.find("per = \"connection\" needs"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"vehicle_types.C70.brake.shoes\"\nmin = 4.0\nmax = 8.0\n");
  EXPECT_NE(e.find("whole numbers"), std::string::npos) << e;
  e = Refusal(dir_, "path = \"draft_gears.MT2.slak_mm\"\nmin = 4.0\nmax = 8.0\n");
  EXPECT_NE(e.find("slack_mm"), std::string::npos) << e;
  EXPECT_EQ(Refusal(dir_, "path = \"draft_gears.MT2.slack_mm\"\nmin = 0.0\nmax = 25.0\n"), "(accepted)");
}

// A calibration output (the layout haulsim calibrate writes) with two correlated
// values and one held at a bound.
void WriteFit(const std::string& path) {
  io::H5File f(path, io::H5File::Mode::kCreate);
  f.SetAttr("/", "kind", "calibration");
  f.WriteStrings("/parameters/name", {"preload", "slack", "angle"}, "1");
  f.WriteStrings("/parameters/path",
                 {"draft_gears.MT2.buff.preload_kN;draft_gears.MT2.draft.preload_kN", "draft_gears.MT2.slack_mm",
                  "draft_gears.MT2.buff.wedge_angle_deg"},
                 "1");
  f.WriteVector("/parameters/value", {220.0, 11.0, 34.0}, "mixed");
  f.WriteVector("/parameters/std_error", {20.0, 1.5, NAN}, "mixed");
  f.WriteVector("/parameters/min", {150.0, 8.0, 26.0}, "mixed");
  f.WriteVector("/parameters/max", {300.0, 20.0, 34.0}, "mixed");
  const double c = 0.8 * 20.0 * 1.5;
  f.WriteMatrix("/covariance", 3, 3, {400.0, c, NAN, c, 2.25, NAN, NAN, NAN, NAN}, "mixed");
}

TEST_F(PlanTest, CalibratedValuesAreDrawnJointlyWithinTheirBounds) {
  Write("base.toml", Base());
  WriteFit(dir_ + "/fit.h5");
  const RunPlan plan = MakePlan(io::LoadStudy(Write("study.toml",
                                                    "scenario = \"base.toml\"\nseed = 3\ndesign = \"lhs\"\nsamples = 4000\n"
                                                    "[[calibration]]\nfile = \"fit.h5\"\n")));
  ASSERT_EQ(plan.P(), 2u);  // the angle has no standard error: held, not drawn
  double m0 = 0, m1 = 0;
  const std::size_t N = plan.rows;
  const double Nd = static_cast<double>(N);
  for (std::size_t r = 0; r < N; ++r) {
    const double a = plan.values[r * 2], b = plan.values[r * 2 + 1];
    ASSERT_GE(a, 150.0);
    ASSERT_LE(a, 300.0);
    ASSERT_GE(b, 8.0);
    ASSERT_LE(b, 20.0);
    m0 += a / Nd;
    m1 += b / Nd;
  }
  double v0 = 0, v1 = 0, c01 = 0;
  for (std::size_t r = 0; r < N; ++r) {
    const double a = plan.values[r * 2] - m0, b = plan.values[r * 2 + 1] - m1;
    v0 += a * a / Nd;
    v1 += b * b / Nd;
    c01 += a * b / Nd;
  }
  // truncation at 150 and 8 (3.5 and 2 sigma) is mild: the moments stay close
  EXPECT_NEAR(m0, 220.0, 1.0);
  EXPECT_NEAR(std::sqrt(v0), 20.0, 1.0);
  EXPECT_NEAR(std::sqrt(v1), 1.5, 0.12);
  EXPECT_NEAR(c01 / std::sqrt(v0 * v1), 0.8, 0.03);
  // a run sets every path of a value, and the held value comes from the fit
  const TrainModel m = BuildRunModel(plan, 7);
  EXPECT_EQ(m.connections[0].buff.preload_N, plan.values[7 * 2] * 1000.0);
  EXPECT_EQ(m.connections[0].draft.preload_N, plan.values[7 * 2] * 1000.0);
  EXPECT_EQ(m.connections[0].slack_m, plan.values[7 * 2 + 1] / 1000.0);
  EXPECT_NEAR(std::atan(m.connections[0].buff.tan_wedge_angle) * 180.0 / M_PI, 34.0, 1e-9);
}

}  // namespace
}  // namespace haulsim::sweep
