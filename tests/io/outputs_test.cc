// The catalogue of trip scalars (src/io/outputs.h): its own consistency, and that the
// documents describing it (docs/hdf5.md, the outputs table of docs/study.md) say the
// same names, paths and units.
#include "io/outputs.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace haulsim::io {
namespace {

std::string ReadDoc(const std::string& name) {
  std::ifstream in(std::string(HAULSIM_SOURCE_DIR) + "/docs/" + name);
  EXPECT_TRUE(in) << name;
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream is(text);
  for (std::string l; std::getline(is, l);) out.push_back(l);
  return out;
}

TEST(Outputs, NamesAndPathsAreUniqueAndAgree) {
  std::set<std::string> names, paths;
  for (const OutputSpec& o : TripScalars()) {
    SCOPED_TRACE(o.name);
    EXPECT_TRUE(names.insert(o.name).second) << "a name twice";
    EXPECT_TRUE(paths.insert(o.h5_path).second) << "a path twice";
    const std::string p = o.h5_path;
    EXPECT_TRUE(p == "/summary/" + std::string(o.name) || p == "/energy/" + std::string(o.name)) << p;
    EXPECT_FALSE(std::string(o.units).empty());
    EXPECT_FALSE(std::string(o.description).empty());
    EXPECT_EQ(std::string(o.description).find('|'), std::string::npos) << "it goes into a markdown table";
    EXPECT_NE(o.value, nullptr);
    if (o.integer) {
      EXPECT_EQ(std::string(o.units), "1");
      EXPECT_FALSE(o.sweep);
    }
  }
  std::vector<std::string> sweep;
  for (const OutputSpec* o : SweepOutputs()) {
    sweep.push_back(o->name);
    EXPECT_EQ(FindSweepOutput(o->name), o);
  }
  EXPECT_EQ(sweep.size(), 19u);
  EXPECT_EQ(FindSweepOutput("draft_gear_stored"), nullptr) << "a trip scalar, not a sweep output";
  EXPECT_EQ(FindSweepOutput("no_such_output"), nullptr);
  EXPECT_EQ(SweepOutputNames().rfind("max_draft_force, max_buff_force, ", 0), 0u) << SweepOutputNames();
}

TEST(Outputs, EachEntryReadsItsOwnField) {
  // every field a different value: two entries reading the same field would collide
  TripResult r;
  double v = 1.0;
  TripSummary& s = r.summary;
  for (double* d : {&s.trip_time_s, &s.distance_m, &s.max_draft_force_N, &s.max_draft_position_m,
                    &s.max_draft_time_s, &s.max_buff_force_N, &s.max_buff_position_m, &s.max_buff_time_s,
                    &s.max_abs_acceleration_mps2, &s.max_speed_mps, &s.max_overspeed_mps, &s.first_brake_time_s,
                    &s.last_application_time_s, &s.last_application_position_m, &s.stopping_distance_m,
                    &s.max_brake_delay_s, &s.max_cylinder_pressure_Pa})
    *d = (v += 1.0) + 0.5;
  s.max_draft_connection = 101;
  s.max_buff_connection = 102;
  s.max_acceleration_vehicle = 103;
  s.steps = 104;
  s.brake_applications = 105;
  s.air_applications = 106;
  s.applications_before_stop = 107;
  s.avoidable_applications = 108;
  s.rejected_steps = 109;
  s.steps_bounded_by_event = 110;
  s.steps_bounded_by_max_step = 111;
  s.steps_bounded_by_velocity = 112;
  s.steps_bounded_by_force = 113;
  s.steps_bounded_by_rate = 114;
  EnergyLedger& e = r.energy;
  for (double* d : {&e.traction, &e.dynamic_brake, &e.propulsion_resistance, &e.curving_resistance, &e.air_brake,
                    &e.gravitational, &e.kinetic, &e.draft_gear, &e.draft_gear_stored, &e.balance_residual})
    *d = (v += 1.0) + 0.25;
  std::map<double, std::string> seen;
  for (const OutputSpec& o : TripScalars()) {
    const double x = o.value(r);
    EXPECT_TRUE(seen.emplace(x, o.name).second) << o.name << " reads the field of " << seen[x];
    EXPECT_EQ(o.integer, x == std::floor(x) && x > 100.0) << o.name;
    if (o.sweep)
      EXPECT_EQ(OutputValue(r, o.name), x) << o.name;
    else
      EXPECT_TRUE(std::isnan(OutputValue(r, o.name))) << o.name << " is not a sweep output";
  }
  EXPECT_EQ(r.summary.max_buff_force_N, OutputValue(r, "max_buff_force"));
  EXPECT_EQ(r.energy.air_brake, OutputValue(r, "air_brake"));
  EXPECT_TRUE(std::isnan(OutputValue(r, "no_such_output")));
}

TEST(Outputs, Hdf5DocListsEveryScalarWithItsUnit) {
  // | `/summary/name` | units | meaning |  and  | `/energy/name` | sign | meaning | (all J)
  static const std::regex summary_row(R"(^\| `(/summary/\w+)` \| ([^|]+?) \| (.*)\|$)");
  static const std::regex energy_row(R"(^\| `(/energy/\w+)` \|)");
  std::map<std::string, std::string> doc_units;
  std::map<std::string, bool> doc_int;
  for (const std::string& l : Lines(ReadDoc("hdf5.md"))) {
    std::smatch m;
    if (std::regex_search(l, m, summary_row)) {
      std::string u = m[2];
      if (u == "m/s²") u = "m/s^2";
      doc_units[m[1]] = u;
      doc_int[m[1]] = std::string(m[3]).find("int64") != std::string::npos;
    } else if (std::regex_search(l, m, energy_row)) {
      doc_units[m[1]] = "J";
      doc_int[m[1]] = false;
    }
  }
  std::set<std::string> catalogued;
  for (const OutputSpec& o : TripScalars()) {
    catalogued.insert(o.h5_path);
    ASSERT_TRUE(doc_units.count(o.h5_path)) << o.h5_path << " is written but not in docs/hdf5.md";
    EXPECT_EQ(doc_units[o.h5_path], o.units) << o.h5_path;
    EXPECT_EQ(doc_int[o.h5_path], o.integer) << o.h5_path << ": int64 in docs/hdf5.md and in the catalogue";
  }
  for (const auto& [path, units] : doc_units)
    EXPECT_TRUE(catalogued.count(path)) << path << " is in docs/hdf5.md but not in the catalogue";
}

TEST(Outputs, StudyDocTableIsTheCatalogue) {
  // | `name` | units | `/path` | description |, in the order of the sweep outputs
  static const std::regex row(R"(^\| `(\w+)` \| ([^|]+?) \| `(/[\w/]+)` \| (.+?) \|$)");
  std::vector<std::vector<std::string>> rows;
  for (const std::string& l : Lines(ReadDoc("study.md"))) {
    std::smatch m;
    if (std::regex_search(l, m, row)) rows.push_back({m[1], m[2], m[3], m[4]});
  }
  const auto& outputs = SweepOutputs();
  ASSERT_EQ(rows.size(), outputs.size()) << "the outputs table of docs/study.md";
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const OutputSpec& o = *outputs[k];
    EXPECT_EQ(rows[k], (std::vector<std::string>{o.name, o.units, o.h5_path, o.description})) << "row " << k + 1;
  }
}

}  // namespace
}  // namespace haulsim::io
