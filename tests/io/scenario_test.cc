// Scenario reading: defaults, overrides, the resolved config, and clear errors.
#include "io/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "engine/units.h"
#include "io/csv.h"

namespace haulsim::io {
namespace {

namespace fs = std::filesystem;
const std::string kImpact = std::string(HAULSIM_SOURCE_DIR) + "/studies/impact/impact_6kmh.toml";

std::string Error(const std::string& path, const std::vector<std::string>& sets = {}) {
  try {
    LoadScenario(path, ScenarioOptions{sets});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Scenario, LoadsStudyWithLibraryAndDefaults) {
  const Scenario s = LoadScenario(kImpact);
  ASSERT_EQ(s.model.n_vehicles(), 2u);
  EXPECT_DOUBLE_EQ(s.model.mass_kg[0], 93e3);
  EXPECT_DOUBLE_EQ(s.model.initial.speed_mps[1], units::KmhToMps(6.0));
  EXPECT_DOUBLE_EQ(s.model.connections[0].draft.slack_m + s.model.connections[0].buff.slack_m, 9.8e-3);
  EXPECT_NE(s.resolved_toml.find("spring_force_full_kN = 934.0"), std::string::npos);
}

TEST(Scenario, SetOverridesAnyScalarByPath) {
  const Scenario s = LoadScenario(kImpact, {{"draft_gears.MT2.slack_mm=20", "vehicle_types.C70.mass_t=80",
                                              "solver.scheme=rk4", "consist.layout=3*C70",
                                              "initial.vehicle_speeds_kmh=[0, 0, 5]"}});
  EXPECT_NEAR(s.model.connections[1].draft.slack_m, 10e-3, 1e-15);
  EXPECT_DOUBLE_EQ(s.model.mass_kg[2], 80e3);
  EXPECT_EQ(s.model.solver.scheme, IntegrationScheme::kRungeKutta4);
  EXPECT_EQ(s.model.n_vehicles(), 3u);
  EXPECT_EQ(s.model.solver.error_estimate, ErrorEstimate::kPlain);  // the default
  const Scenario f = LoadScenario(kImpact, {{"solver.error_estimate=filtered"}});
  EXPECT_EQ(f.model.solver.error_estimate, ErrorEstimate::kFiltered);
  EXPECT_NE(f.resolved_toml.find("error_estimate = \"filtered\""), std::string::npos);
  const Scenario ros2 = LoadScenario(kImpact, {{"solver.scheme=rosenbrock2"}});
  EXPECT_EQ(ros2.model.solver.scheme, IntegrationScheme::kRosenbrock2);
  EXPECT_EQ(LoadScenario(kImpact).model.solver.scheme, IntegrationScheme::kRosenbrock2Midpoint);  // the default
  // the branch weight's shape: linear by default, cubic on request, on every connection
  EXPECT_EQ(LoadScenario(kImpact).model.connections[0].smoothing_shape, SmoothingShape::kLinear);
  const Scenario cubic = LoadScenario(kImpact, {{"draft_gears.MT2.smoothing_shape=cubic"}});
  EXPECT_EQ(cubic.model.connections[0].smoothing_shape, SmoothingShape::kCubic);
  EXPECT_NE(cubic.resolved_toml.find("smoothing_shape = \"cubic\""), std::string::npos);
}

TEST(Scenario, ResolvedConfigReadsBackToTheSameModel) {
  const Scenario a = LoadScenario(kImpact, {{"draft_gears.MT2.draft.preload_kN=123.456"}});
  const fs::path tmp = fs::temp_directory_path() / "haulsim_resolved_test.toml";
  std::ofstream(tmp) << a.resolved_toml;
  const Scenario b = LoadScenario(tmp.string());
  fs::remove(tmp);
  EXPECT_EQ(a.resolved_toml.substr(a.resolved_toml.find('\n', a.resolved_toml.find("# source"))),
            b.resolved_toml.substr(b.resolved_toml.find('\n', b.resolved_toml.find("# source"))));
  EXPECT_EQ(a.model.connections[0].draft.preload_N, b.model.connections[0].draft.preload_N);
  EXPECT_EQ(a.model.mass_kg, b.model.mass_kg);
}

TEST(Scenario, ErrorsNameKeyValueAndAllowedRange) {
  std::string e = Error(kImpact, {"vehicle_types.C70.mass_t=-5"});
  EXPECT_NE(e.find("vehicle_types.C70.mass_t"), std::string::npos) << e;
  EXPECT_NE(e.find("-5"), std::string::npos) << e;
  EXPECT_NE(e.find("(0, 1000]"), std::string::npos) << e;
  e = Error(kImpact, {"solver.stepp_s=0.1"});
  EXPECT_NE(e.find("unknown key 'solver.stepp_s'"), std::string::npos) << e;
  EXPECT_NE(e.find("step_s"), std::string::npos) << e;  // lists what is allowed
  e = Error(kImpact, {"solver.scheme=euler"});
  EXPECT_NE(e.find("\"rosenbrock2\""), std::string::npos) << e;
  EXPECT_NE(e.find("\"rosenbrock2_midpoint\""), std::string::npos) << e;
  e = Error(kImpact, {"solver.error_estimate=smooth"});
  EXPECT_NE(e.find("solver.error_estimate"), std::string::npos) << e;
  EXPECT_NE(e.find("smooth"), std::string::npos) << e;
  EXPECT_NE(e.find("\"filtered\""), std::string::npos) << e;
  e = Error(kImpact, {"draft_gears.MT2.smoothing_shape=quintic"});
  EXPECT_NE(e.find("draft_gears.MT2.smoothing_shape"), std::string::npos) << e;
  EXPECT_NE(e.find("quintic"), std::string::npos) << e;
  EXPECT_NE(e.find("\"linear\", \"cubic\""), std::string::npos) << e;
  e = Error(kImpact, {"consist.layout=2*C99"});
  EXPECT_NE(e.find("unknown vehicle type 'C99'"), std::string::npos) << e;
  e = Error(kImpact, {"route.file=missing.csv"});
  EXPECT_NE(e.find("route.file"), std::string::npos) << e;
  EXPECT_NE(e.find("missing.csv"), std::string::npos) << e;
  e = Error(kImpact, {"draft_gears.MT2.draft.mu_kinetic=0.6"});
  EXPECT_NE(e.find("tan(wedge_angle_deg)"), std::string::npos) << e;
  EXPECT_NE(e.find("draft_gears.MT2.draft.mu_kinetic = 0.6"), std::string::npos) << e;
  e = Error(kImpact, {"initial.vehicle_speeds_kmh=[1, 2, 3]"});
  EXPECT_NE(e.find("3 entries"), std::string::npos) << e;
  e = Error("/nonexistent/scenario.toml");
  EXPECT_NE(e.find("/nonexistent/scenario.toml"), std::string::npos) << e;
}

TEST(Scenario, AirBrakeErrorsNameTheKey) {
  std::string e = Error(kImpact, {"air_brake.f1_propagation_speed_kPa_mps=[[50, 0], [170, 190]]"});
  EXPECT_NE(e.find("air_brake.f1_propagation_speed_kPa_mps"), std::string::npos) << e;
  EXPECT_NE(e.find("must be > 0"), std::string::npos) << e;
  e = Error(kImpact, {"air_brake.f2_max_pressure_kPa_kPa=[[50, 300], [170, 200]]"});
  EXPECT_NE(e.find("not monotone"), std::string::npos) << e;
  e = Error(kImpact, {"air_brake.f1_propagation_speed_kPa_mps=[[50, 200], [100, 150]]"});
  EXPECT_NE(e.find("not monotone"), std::string::npos) << e;
  e = Error(kImpact, {"air_brake.full_service_reduction_kPa=700"});
  EXPECT_NE(e.find("air_brake.full_service_reduction_kPa"), std::string::npos) << e;
  EXPECT_NE(e.find("600"), std::string::npos) << e;  // the pipe pressure bounds it
  e = Error(kImpact, {"air_brake.sources=list", "air_brake.source_vehicles=[0, 5]", "air_brake.source_delays_s=[0, 1]"});
  EXPECT_NE(e.find("outside the consist"), std::string::npos) << e;
  EXPECT_NE(e.find("0 to 1"), std::string::npos) << e;
  e = Error(kImpact, {"air_brake.sources=radio"});
  EXPECT_NE(e.find("\"dp\""), std::string::npos) << e;
}

TEST(RouteCsv, ReadsGradeOrElevationAndRejectsBadRows) {
  const fs::path dir = fs::temp_directory_path() / "haulsim_route_test";
  fs::create_directories(dir);
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream((dir / name).string()) << text;
    return (dir / name).string();
  };
  const Route r = ReadRouteCsv(write("g.csv",
                                     "# grades\nposition_km,grade_permille,curve_radius_m,speed_limit_kmh\n"
                                     "0,10,,80\n1,-5,300,60\n3,0,0,80\n"));
  EXPECT_DOUBLE_EQ(r.Elevation(1000.0), 10.0);
  EXPECT_DOUBLE_EQ(r.Elevation(3000.0), 0.0);
  EXPECT_DOUBLE_EQ(r.Grade(500.0), 0.01);
  EXPECT_DOUBLE_EQ(r.CurveRadius(1500.0), 300.0);
  EXPECT_DOUBLE_EQ(r.SpeedLimit(2000.0), units::KmhToMps(60.0));
  const std::string bad = write("bad.csv", "position_m,elevation_m,speed_limit_kmh\n0,0,80\n100,1,80\n100,2,80\n");
  try {
    ReadRouteCsv(bad);
    ADD_FAILURE();
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("bad.csv:4"), std::string::npos) << m;
    EXPECT_NE(m.find("increase"), std::string::npos) << m;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace haulsim::io
