// The parameter table (src/io/parameters.h): every binding round-trips (file value ->
// model -> value) through each road that sets it (the scenario reader with --set, a
// whole-train or type value, a per-element value), and each road refuses a value
// outside the binding's range with the path, the value and the range.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <sstream>
#include <string>

#include "io/input_error.h"
#include "io/parameters.h"
#include "io/scenario.h"

namespace haulsim::io {
namespace {

const std::string kImpact = std::string(HAULSIM_SOURCE_DIR) + "/studies/impact/impact_6kmh.toml";
// the impact scenario gives one speed per vehicle; initial.speed_kmh needs them gone
const std::string kOneSpeed = "initial.vehicle_speeds_kmh=[]";

// A path for the binding in the impact scenario: the wagon type C70 (the locomotive
// HXD1 for locomotive-only keys) and the wedge-spring gear MT2.
std::string PathFor(const Binding& b) {
  if (b.section == "vehicle_types") return "vehicle_types." + std::string(b.locomotive_only ? "HXD1" : "C70") + "." + b.key;
  if (b.section == "draft_gears") return "draft_gears.MT2." + b.key;
  return b.section + "." + b.key;
}

// A value inside the range, away from the default so that a round trip means something,
// and (for the few values tied by rules) on the allowed side of them.
double InsideValue(const Binding& b, double nominal) {
  double v = nominal != 0.0 ? nominal * 1.1 : b.lo + 0.1 * (b.hi - b.lo);
  if (b.integer) v = std::round(v) == nominal ? std::round(v) + 1.0 : std::round(v);
  if (!b.InRange(v)) v = 0.5 * (b.lo + b.hi);
  return v;
}

double OutsideValue(const Binding& b) {
  const double v = b.hi + 0.5 * (b.hi - b.lo) + 1.0;
  return b.integer ? std::floor(v) : v;
}

std::string Text(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

void ExpectClose(double got, double want, const std::string& what) {
  EXPECT_NEAR(got, want, 1e-12 * std::max(1.0, std::abs(want))) << what;
}

TEST(ParameterTable, PathsAreUniqueAndEveryBindingIsComplete) {
  std::set<std::string> seen;
  for (const Binding& b : ParameterTable()) {
    SCOPED_TRACE(b.Pattern());
    EXPECT_TRUE(seen.insert(b.Pattern()).second) << "bound twice";
    EXPECT_FALSE(b.description.empty());
    EXPECT_FALSE(b.si_unit.empty());
    EXPECT_LT(b.lo, b.hi);
    if (b.default_value) {
      EXPECT_TRUE(b.InRange(*b.default_value)) << "default outside its own range";
    }
    if (b.default_locomotive) {
      EXPECT_TRUE(b.InRange(*b.default_locomotive));
    }
    const int pairs = (b.set_train ? 1 : 0) + (b.set_vehicle ? 1 : 0) + (b.set_gear ? 1 : 0);
    EXPECT_EQ(pairs, 1);
    // the unit conversion and its inverse agree
    const double x = b.default_value.value_or(1.0) + 0.25;
    ExpectClose(b.conversion.FromSi(b.conversion.ToSi(x)), x, "conversion");
  }
  EXPECT_GT(ParameterTable().size(), 80u);
}

TEST(ParameterTable, EveryBindingRoundTripsThroughEveryRoad) {
  const Scenario base = LoadScenario(kImpact);
  for (const Binding& b : ParameterTable()) {
    const std::string path = PathFor(b);
    SCOPED_TRACE(path);
    const ParameterRef ref = ResolveParameter(base.model, path);
    ASSERT_EQ(ref.binding, &b);
    const double nominal = GetParameter(base.model, ref);
    const double v = InsideValue(b, nominal);
    ASSERT_TRUE(b.InRange(v));

    // road 1: the scenario reader (--set, as a file value would be)
    const Scenario set = LoadScenario(kImpact, {{kOneSpeed, path + "=" + Text(v)}});
    ExpectClose(GetParameter(set.model, ref), v, "--set, library record");
    for (std::size_t e : ParameterElements(set.model, ref)) ExpectClose(GetElementParameter(set.model, ref, e), v, "--set, element");

    // road 2: a whole-train or type value set on a built model
    TrainModel m = base.model;
    SetParameter(m, ref, v);
    FinishParameters(m);
    ExpectClose(GetParameter(m, ref), v, "SetParameter");
    for (std::size_t e : ParameterElements(m, ref)) ExpectClose(GetElementParameter(m, ref, e), v, "SetParameter, element");

    // road 3: one element's value
    if (b.owner != Owner::kTrain) {
      const std::vector<std::size_t> el = ParameterElements(base.model, ref);
      if (!el.empty()) {
        TrainModel p = base.model;
        SetElementParameter(p, ref, el.back(), v);
        FinishParameters(p);
        ExpectClose(GetElementParameter(p, ref, el.back()), v, "SetElementParameter");
        ExpectClose(GetParameter(p, ref), nominal, "the library record is untouched by an element value");
      }
    }

    // each road refuses a value outside the range, naming path, value and range
    const double bad = OutsideValue(b);
    try {
      LoadScenario(kImpact, {{kOneSpeed, path + "=" + Text(bad)}});
      ADD_FAILURE() << "--set accepted " << bad;
    } catch (const InputError& err) {
      const std::string msg = err.what();
      EXPECT_NE(msg.find(path.substr(path.rfind('.') + 1)), std::string::npos) << msg;
      EXPECT_NE(msg.find("is not allowed"), std::string::npos) << msg;
    }
    TrainModel r = base.model;
    try {
      SetParameter(r, ref, bad);
      ADD_FAILURE() << "SetParameter accepted " << bad;
    } catch (const InputError& err) {
      const std::string msg = err.what();
      EXPECT_NE(msg.find(path + " = "), std::string::npos) << msg;
      EXPECT_NE(msg.find(b.RangeText()), std::string::npos) << msg;
    }
    if (b.owner != Owner::kTrain && !ParameterElements(base.model, ref).empty()) {
      EXPECT_THROW(SetElementParameter(r, ref, ParameterElements(base.model, ref)[0], bad), InputError);
    }
  }
}

TEST(ParameterTable, PerVehicleValuesReachTheArraysTheEngineReads) {
  const Scenario base = LoadScenario(kImpact);
  TrainModel m = base.model;
  const ParameterRef mass = ResolveParameter(m, "vehicle_types.C70.mass_t");
  const ParameterRef rot = ResolveParameter(m, "vehicle_types.C70.rotating_mass_fraction");
  SetElementParameter(m, mass, 1, 80.0);
  SetElementParameter(m, rot, 1, 0.05);
  FinishParameters(m);
  EXPECT_EQ(m.mass_kg[1], 80000.0);
  EXPECT_EQ(m.inertia_kg[1], 80000.0 * 1.05);
  EXPECT_EQ(m.mass_kg[0], base.model.mass_kg[0]);
  Validate(m);
  // a value that passes no range check (set on the record directly) is caught by
  // Validate, in model terms, naming the vehicle
  m.vehicles[1].mass_kg = -3490.0;
  FinishParameters(m);
  try {
    Validate(m);
    ADD_FAILURE() << "a negative mass passed Validate";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("vehicle 1 (C70)"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("-3490 kg"), std::string::npos) << e.what();
  }
}

TEST(ParameterTable, SlackAndItsDraftShareSplitPerConnection) {
  const Scenario base = LoadScenario(kImpact);
  TrainModel m = base.model;
  const ParameterRef slack = ResolveParameter(m, "draft_gears.MT2.slack_mm");
  const ParameterRef frac = ResolveParameter(m, "draft_gears.MT2.slack_draft_fraction");
  SetParameter(m, slack, 20.0);
  SetElementParameter(m, frac, 0, 0.25);
  EXPECT_DOUBLE_EQ(m.connections[0].draft.slack_m, 0.005);
  EXPECT_DOUBLE_EQ(m.connections[0].buff.slack_m, 0.015);
  EXPECT_DOUBLE_EQ(m.gears[0].draft.slack_m, 0.010);  // the library gear keeps its share
}

TEST(ParameterTable, RulesTieValuesAndNameTheValueToChange) {
  const Scenario base = LoadScenario(kImpact);
  TrainModel m = base.model;
  EXPECT_TRUE(CheckRules(m, true).empty());
  SetElementParameter(m, ResolveParameter(m, "draft_gears.MT2.buff.mu_kinetic"), 0, 0.6);
  const auto v = CheckRules(m, true);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].path, "draft_gears.MT2.buff.mu_kinetic");
  EXPECT_EQ(v[0].element, "connection 0");
  SetParameter(m, ResolveParameter(m, "air_brake.brake_pipe_pressure_kPa"), 100.0);
  bool pipe = false;
  for (const RuleViolation& r : CheckRules(m, false)) pipe = pipe || r.path == "air_brake.full_service_reduction_kPa";
  EXPECT_TRUE(pipe);
}

TEST(ParameterTable, UnknownPathsAndWrongKindsAreRefusedWithWhatIsAllowed) {
  const Scenario base = LoadScenario(kImpact);
  auto msg = [&](const std::string& path) {
    try {
      ResolveParameter(base.model, path);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(msg("draft_gears.MT9.slack_mm").find("MT2"), std::string::npos);
  EXPECT_NE(msg("draft_gears.MT2.slak_mm").find("slack_mm"), std::string::npos);
  EXPECT_NE(msg("vehicle_types.C70.adhesion_coefficient").find("locomotive types only"), std::string::npos);
  EXPECT_NE(msg("draft_gears.MT2_table.draft.preload_kN").find("wedge-spring gears only"), std::string::npos);
  EXPECT_NE(msg("weather.wind_mps").find("haulsim params"), std::string::npos);
}

TEST(ParameterTable, TheReaderDefaultsAreTheTableDefaults) {
  // a scenario that leaves a value out gets the table's default (wagon or locomotive)
  const Scenario base = LoadScenario(kImpact);
  const std::string resolved = base.resolved_toml;
  for (const Binding& b : ParameterTable()) {
    if (!b.default_value || b.section == "vehicle_types" || b.section == "draft_gears") continue;
    if (b.section == "solver" || b.section == "initial") continue;  // the impact scenario sets some of these
    const ParameterRef ref = ResolveParameter(base.model, PathFor(b));
    ExpectClose(GetParameter(base.model, ref), *b.default_value, PathFor(b));
  }
}

}  // namespace
}  // namespace haulsim::io
