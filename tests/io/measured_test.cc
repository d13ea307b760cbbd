// Measured-data reader (docs/measured-data.md): SI values, signs and offsets; every
// bad file names the file, the line and the channel; the shipped campaigns read.
#include "io/measured.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

#include "io/input_error.h"

namespace haulsim::io {
namespace {
namespace fs = std::filesystem;

const char* kImpactToml = R"(# a small impact test
type = "impact"
data = "imp.csv"
description = "unit-test impact"
sample_rate_Hz = 1000.0

[impact]
masses_t = [93.0, 80.0]
speed_kmh = 7.2
time_zero = "neutral"

[[channel]]
name = "t"
quantity = "time"
column = "time_ms"
unit = "ms"

[[channel]]
name = "force"
quantity = "coupler_force"
column = "force_kN"
unit = "kN"
sign = "compression_positive"
offset = 3.0
noise = 5.0

[[channel]]
name = "defl"
quantity = "deflection"
column = "travel"
unit = "mm"
sign = "buff_positive"
noise = 0.2

[[channel]]
name = "v_rear"
quantity = "speed"
column = "v_rear_kmh"
unit = "km/h"
vehicle = 1
)";

const char* kImpactCsv = R"(# force compression-positive, deflection buff-positive
time_ms,force_kN,travel,v_rear_kmh,spare
0,3,0,7.2,
1,103,10,7.1,1
2,-47,20,7.0,nan
3,3,15,6.9,2
)";

const char* kRigToml = R"(type = "brake_rig"
data = "rig.csv"
description = "unit-test rig"
sample_rate_Hz = 10.0

[brake_rig]
cars = 5
application = "full_service"
reduction_kPa = 170.0
car_length_m = 12.0
time_zero = "application"

[[channel]]
name = "time"
quantity = "time"
column = "time_s"
unit = "s"

[[channel]]
name = "p_lead"
quantity = "pressure"
column = "p_lead_bar"
unit = "bar"
vehicle = 0
offset = 0.1

[[channel]]
name = "p_tail"
quantity = "pressure"
column = "p_tail"
unit = "Pa"
vehicle = 4
noise = 3000.0
)";

const char* kRigCsv = R"(time_s,p_lead_bar,p_tail
0.0,0.1,0
0.1,1.1,0
0.2,2.1,1000
0.3,3.1,2000
)";

class Measured : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("haulsim_measured_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Write(const std::string& name, const std::string& text) const {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  // Writes the impact pair (with edits) and returns the metadata path.
  std::string Impact(const std::string& toml = kImpactToml, const std::string& csv = kImpactCsv) const {
    Write("imp.csv", csv);
    return Write("imp.toml", toml);
  }
  std::string Rig(const std::string& toml = kRigToml, const std::string& csv = kRigCsv) const {
    Write("rig.csv", csv);
    return Write("rig.toml", toml);
  }

  fs::path dir_;
};

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << "test bug: '" << from << "' not in the template";
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

// The 1-based line of the first line of `text` that contains `needle`.
int LineWith(const std::string& text, const std::string& needle) {
  int line = 1;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t end = text.find('\n', start);
    const std::string l = text.substr(start, end == std::string::npos ? std::string::npos : end - start);
    if (l.find(needle) != std::string::npos) return line;
    if (end == std::string::npos) break;
    start = end + 1;
    ++line;
  }
  ADD_FAILURE() << "test bug: '" << needle << "' not found";
  return -1;
}

// Reading `meta` fails with a message naming `file` (its name), `file:line` and
// the channel (if any).
void ExpectFails(const std::string& meta, const std::string& file, int line, const std::string& channel,
                 const std::string& also = "") {
  try {
    ReadMeasuredTest(meta);
    ADD_FAILURE() << "accepted a bad test (expected an error at " << file << ":" << line << ")";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file + ":" + std::to_string(line) + ":"), std::string::npos) << msg;
    if (!channel.empty()) {
      EXPECT_NE(msg.find(channel), std::string::npos) << msg;
    }
    if (!also.empty()) {
      EXPECT_NE(msg.find(also), std::string::npos) << msg;
    }
  }
}

TEST_F(Measured, ImpactReadsInSiWithSignsAndOffsetRemoved) {
  const MeasuredTest t = ReadMeasuredTest(Impact());
  EXPECT_EQ(t.id, "imp");
  EXPECT_EQ(t.type, TestType::kImpact);
  EXPECT_EQ(t.description, "unit-test impact");
  EXPECT_EQ(t.time_zero, "neutral");
  EXPECT_EQ(t.time_channel, "t");
  EXPECT_EQ(fs::path(t.data_path).filename(), "imp.csv");
  ASSERT_EQ(t.masses_kg.size(), 2u);
  EXPECT_DOUBLE_EQ(t.masses_kg[0], 93e3);
  EXPECT_DOUBLE_EQ(t.masses_kg[1], 80e3);
  EXPECT_DOUBLE_EQ(t.impact_speed_mps, 2.0);
  EXPECT_DOUBLE_EQ(t.sample_rate_Hz, 1000.0);
  ASSERT_EQ(t.time_s.size(), 4u);
  EXPECT_DOUBLE_EQ(t.time_s[1], 1e-3);
  EXPECT_DOUBLE_EQ(t.duration_s(), 3e-3);
  EXPECT_EQ(t.csv_line, (std::vector<int>{3, 4, 5, 6}));
  ASSERT_EQ(t.channels.size(), 3u);  // the time channel is time_s, not a channel

  const MeasuredChannel* f = t.Find(Quantity::kCouplerForce);
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->name, "force");
  EXPECT_EQ(f->unit, "kN");
  EXPECT_EQ(f->sign, "compression_positive");
  EXPECT_DOUBLE_EQ(f->offset, 3e3);
  EXPECT_DOUBLE_EQ(f->noise, 5e3);
  EXPECT_EQ(f->meta_line, LineWith(kImpactToml, "name = \"force\"") - 1);
  // raw 3 kN is the unloaded reading; 103 kN compression is -100 kN in haulsim's frame
  const std::vector<double> force = {0.0, -100e3, 50e3, 0.0};
  for (std::size_t i = 0; i < force.size(); ++i) EXPECT_NEAR(f->values[i], force[i], 1e-6) << i;

  const MeasuredChannel* d = t.Find(Quantity::kDeflection);
  ASSERT_NE(d, nullptr);
  const std::vector<double> defl = {0.0, -0.010, -0.020, -0.015};  // buff is negative
  for (std::size_t i = 0; i < defl.size(); ++i) EXPECT_NEAR(d->values[i], defl[i], 1e-12) << i;
  EXPECT_DOUBLE_EQ(d->noise, 0.2e-3);

  EXPECT_EQ(t.Find(Quantity::kSpeed, 0), nullptr);
  const MeasuredChannel* v = t.Find(Quantity::kSpeed, 1);
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->vehicle, 1);
  EXPECT_EQ(v->sign, "forward_positive");
  EXPECT_NEAR(v->values[0], 2.0, 1e-12);
  EXPECT_NEAR(v->values[3], 6.9 / 3.6, 1e-12);
  EXPECT_EQ(t.Find(Quantity::kPressure), nullptr);
}

TEST_F(Measured, OtherSignsAndUnits) {
  std::string toml = Replace(kImpactToml, "sign = \"compression_positive\"", "sign = \"tension_positive\"");
  toml = Replace(toml, "sign = \"buff_positive\"", "sign = \"draft_positive\"");
  toml = Replace(toml, "vehicle = 1", "vehicle = 1\nsign = \"backward_positive\"");
  const MeasuredTest t = ReadMeasuredTest(Impact(toml));
  EXPECT_NEAR(t.Find(Quantity::kCouplerForce)->values[1], 100e3, 1e-6);
  EXPECT_NEAR(t.Find(Quantity::kDeflection)->values[1], 0.010, 1e-12);
  EXPECT_NEAR(t.Find(Quantity::kSpeed, 1)->values[0], -2.0, 1e-12);
  // force in MN and N, deflection in m, time in s, speed in m/s
  std::string csv = Replace(kImpactCsv, "time_ms,force_kN,travel,v_rear_kmh", "time_s,force_MN,travel_m,v_rear_mps");
  csv = Replace(csv, "\n1,", "\n0.001,");
  csv = Replace(csv, "\n2,", "\n0.002,");
  csv = Replace(csv, "\n3,", "\n0.003,");
  toml = Replace(kImpactToml, "column = \"time_ms\"\nunit = \"ms\"", "column = \"time_s\"\nunit = \"s\"");
  toml = Replace(toml, "column = \"force_kN\"\nunit = \"kN\"", "column = \"force_MN\"\nunit = \"MN\"");
  toml = Replace(toml, "column = \"travel\"\nunit = \"mm\"", "column = \"travel_m\"\nunit = \"m\"");
  toml = Replace(toml, "column = \"v_rear_kmh\"\nunit = \"km/h\"", "column = \"v_rear_mps\"\nunit = \"m/s\"");
  const MeasuredTest u = ReadMeasuredTest(Impact(toml, csv));
  EXPECT_NEAR(u.Find(Quantity::kCouplerForce)->values[1], -100e6, 1e-3);  // (103 - 3) MN
  EXPECT_NEAR(u.Find(Quantity::kDeflection)->values[1], -10.0, 1e-12);
  EXPECT_NEAR(u.Find(Quantity::kSpeed, 1)->values[0], 7.2, 1e-12);
  EXPECT_DOUBLE_EQ(u.time_s[3], 0.003);
}

TEST_F(Measured, RigReadsPressuresInPascal) {
  const MeasuredTest t = ReadMeasuredTest(Rig());
  EXPECT_EQ(t.type, TestType::kBrakeRig);
  EXPECT_EQ(t.cars, 5);
  EXPECT_EQ(t.application, "full_service");
  EXPECT_DOUBLE_EQ(t.reduction_Pa, 170e3);
  EXPECT_DOUBLE_EQ(t.car_length_m, 12.0);
  EXPECT_EQ(t.time_zero, "application");
  const MeasuredChannel* lead = t.Find(Quantity::kPressure, 0);
  const MeasuredChannel* tail = t.Find(Quantity::kPressure, 4);
  ASSERT_NE(lead, nullptr);
  ASSERT_NE(tail, nullptr);
  EXPECT_EQ(t.Find(Quantity::kPressure, 2), nullptr);
  EXPECT_NEAR(lead->values[0], 0.0, 1e-9);
  EXPECT_NEAR(lead->values[3], 3e5, 1e-9);  // (3.1 - 0.1) bar
  EXPECT_NEAR(lead->offset, 1e4, 1e-9);
  EXPECT_NEAR(tail->values[3], 2000.0, 1e-9);
  EXPECT_DOUBLE_EQ(tail->noise, 3000.0);
  // emergency: no reduction; car length optional
  std::string toml = Replace(kRigToml, "application = \"full_service\"\nreduction_kPa = 170.0\ncar_length_m = 12.0\n",
                             "application = \"emergency\"\n");
  const MeasuredTest e = ReadMeasuredTest(Rig(toml));
  EXPECT_EQ(e.application, "emergency");
  EXPECT_EQ(e.reduction_Pa, 0.0);
  EXPECT_EQ(e.car_length_m, 0.0);
}

// ---- bad CSV data: the CSV file, its line and the channel ----------------------

TEST_F(Measured, TimeNotStrictlyIncreasing) {
  const std::string csv = Replace(kImpactCsv, "\n2,-47", "\n1,-47");
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "1,-47"), "'t'", "increase strictly");
  const std::string back = Replace(kImpactCsv, "\n3,3,15", "\n1.5,3,15");
  ExpectFails(Impact(kImpactToml, back), "imp.csv", LineWith(back, "1.5,3,15"), "'t'", "increase strictly");
}

TEST_F(Measured, EmptyOrNanCellInAChannelInUse) {
  std::string csv = Replace(kImpactCsv, "\n2,-47,20", "\n2,,20");
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "2,,20"), "'force'", "empty or NaN");
  csv = Replace(kImpactCsv, "\n1,103,10", "\n1,103,NaN");
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "1,103,NaN"), "'defl'", "empty or NaN");
  csv = Replace(kImpactCsv, "\n3,3,15,6.9,2", "\n3,3,15");  // a short row: the speed cell is empty
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "3,3,15"), "'v_rear'", "empty or NaN");
  csv = Replace(kImpactCsv, "\n1,103", "\nnan,103");
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "nan,103"), "'t'", "empty or NaN");
}

TEST_F(Measured, GapInTheTimeColumn) {
  std::string csv = Replace(kImpactCsv, "\n3,3,15", "\n4,3,15");
  ExpectFails(Impact(kImpactToml, csv), "imp.csv", LineWith(csv, "4,3,15"), "'t'", "gap");
}

// ---- bad metadata: the metadata file, its line and the channel -------------------

TEST_F(Measured, MissingColumn) {
  const std::string toml = Replace(kImpactToml, "column = \"travel\"", "column = \"travel_mm\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "column = \"travel_mm\""), "defl", "no such column");
}

TEST_F(Measured, UnitNotAllowedForTheQuantity) {
  std::string toml = Replace(kImpactToml, "unit = \"kN\"", "unit = \"kPa\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "unit = \"kPa\""), "force", "\"N\", \"kN\", \"MN\"");
  toml = Replace(kImpactToml, "unit = \"km/h\"", "unit = \"kmh\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "unit = \"kmh\""), "v_rear", "\"m/s\", \"km/h\"");
  toml = Replace(kImpactToml, "unit = \"ms\"", "unit = \"min\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "unit = \"min\""), "channel.t.", "\"s\", \"ms\"");
  toml = Replace(kRigToml, "unit = \"Pa\"", "unit = \"psi\"");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "unit = \"psi\""), "p_tail", "\"Pa\", \"kPa\", \"bar\"");
}

TEST_F(Measured, HeaderUnitContradictsTheMetadata) {
  // header force_kN, metadata N
  std::string toml = Replace(kImpactToml, "unit = \"kN\"", "unit = \"N\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "unit = \"N\""), "force", "force_kN");
  // header time_ms, metadata s
  toml = Replace(kImpactToml, "unit = \"ms\"", "unit = \"s\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "unit = \"s\""), "channel.t.", "time_ms");
  // header p_lead_bar, metadata kPa
  toml = Replace(kRigToml, "unit = \"bar\"", "unit = \"kPa\"");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "unit = \"kPa\""), "p_lead", "p_lead_bar");
}

TEST_F(Measured, SampleRateInconsistentWithTheTimeColumn) {
  std::string toml = Replace(kImpactToml, "sample_rate_Hz = 1000.0", "sample_rate_Hz = 1020.0");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "sample_rate_Hz"), "'t'", "1 %");
  toml = Replace(kImpactToml, "sample_rate_Hz = 1000.0", "sample_rate_Hz = 1008.0");  // within 1 %: fine
  EXPECT_NO_THROW(ReadMeasuredTest(Impact(toml)));
  toml = Replace(kImpactToml, "sample_rate_Hz = 1000.0", "sample_rate_Hz = 400.0");  // every step is off
  ExpectFails(Impact(toml), "imp.csv", 4, "'t'", "sampling interval");
}

TEST_F(Measured, UnknownKeys) {
  std::string toml = Replace(kImpactToml, "offset = 3.0", "ofset = 3.0");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "ofset"), "channel.force.ofset", "unknown key");
  toml = Replace(kImpactToml, "speed_kmh = 7.2", "speed_kmh = 7.2\ngrade = 0.0");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "grade"), "impact.grade", "unknown key");
  toml = Replace(kImpactToml, "sample_rate_Hz = 1000.0", "sample_rate_Hz = 1000.0\noperator = \"me\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "operator"), "", "unknown key 'operator'");
}

TEST_F(Measured, MissingRequiredKeys) {
  // in a channel: the line of its [[channel]] table and the channel's name
  std::string toml = Replace(kImpactToml, "unit = \"kN\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"force\"") - 1, "channel.force.unit", "required");
  toml = Replace(kImpactToml, "column = \"travel\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"defl\"") - 1, "channel.defl.column", "required");
  toml = Replace(kImpactToml, "sign = \"compression_positive\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"force\"") - 1, "channel.force.sign", "required");
  toml = Replace(kImpactToml, "vehicle = 1\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"v_rear\"") - 1, "channel.v_rear.vehicle",
              "required");
  toml = Replace(kImpactToml, "name = \"defl\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "quantity = \"deflection\"") - 1, "channel[3].name",
              "required");
  // in the test tables
  toml = Replace(kImpactToml, "speed_kmh = 7.2\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "[impact]"), "impact.speed_kmh", "required");
  toml = Replace(kImpactToml, "time_zero = \"neutral\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "[impact]"), "impact.time_zero", "required");
  toml = Replace(kRigToml, "reduction_kPa = 170.0\n", "");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "[brake_rig]"), "brake_rig.reduction_kPa", "required");
  toml = Replace(kRigToml, "cars = 5\n", "");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "[brake_rig]"), "brake_rig.cars", "required");
  // at the top
  toml = Replace(kImpactToml, "sample_rate_Hz = 1000.0\n", "");
  ExpectFails(Impact(toml), "imp.toml", 1, "", "sample_rate_Hz is required");
  toml = Replace(kImpactToml, "description = \"unit-test impact\"\n", "");
  ExpectFails(Impact(toml), "imp.toml", 1, "", "description is required");
}

TEST_F(Measured, OtherMetadataMistakes) {
  // exactly one time channel
  std::string toml = std::string(kImpactToml) +
                     "\n[[channel]]\nname = \"t2\"\nquantity = \"time\"\ncolumn = \"time_ms\"\nunit = \"ms\"\n";
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"t2\"") - 1, "t2", "second time channel");
  toml = Replace(kImpactToml, "[[channel]]\nname = \"t\"\nquantity = \"time\"\ncolumn = \"time_ms\"\nunit = \"ms\"\n\n", "");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "[[channel]]"), "", "quantity = \"time\"");
  // one name, one channel per quantity (and vehicle)
  toml = Replace(kImpactToml, "name = \"defl\"", "name = \"force\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "quantity = \"deflection\"") - 2, "force", "used twice");
  toml = Replace(kRigToml, "vehicle = 4", "vehicle = 0");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "name = \"p_tail\"") - 1, "p_tail", "same pressure");
  // a vehicle out of range; a vehicle where none applies
  toml = Replace(kRigToml, "vehicle = 4", "vehicle = 5");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "vehicle = 5"), "channel.p_tail.vehicle", "[0, 4]");
  toml = Replace(kImpactToml, "sign = \"buff_positive\"", "sign = \"buff_positive\"\nvehicle = 0");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "vehicle = 0"), "channel.defl.vehicle", "does not apply");
  // a bad sign, a bad quantity, a quantity that does not belong to the test type
  toml = Replace(kImpactToml, "sign = \"buff_positive\"", "sign = \"compression_positive\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "name = \"defl\"") + 4, "defl",
              "draft_positive");
  toml = Replace(kImpactToml, "quantity = \"speed\"", "quantity = \"velocity\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "velocity"), "v_rear", "not allowed");
  toml = Replace(kImpactToml, "quantity = \"speed\"\ncolumn = \"v_rear_kmh\"\nunit = \"km/h\"",
                 "quantity = \"pressure\"\ncolumn = \"v_rear_kmh\"\nunit = \"kPa\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "quantity = \"pressure\""), "v_rear", "does not belong");
  toml = Replace(kRigToml, "unit = \"s\"\n", "unit = \"s\"\noffset = 1.0\n");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "offset = 1.0"), "channel.time.offset", "does not apply");
  // values out of range
  toml = Replace(kImpactToml, "noise = 5.0", "noise = -5.0");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "noise = -5.0"), "channel.force.noise", "not allowed");
  toml = Replace(kImpactToml, "masses_t = [93.0, 80.0]", "masses_t = [93.0]");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "masses_t"), "impact.masses_t", "exactly 2");
  toml = Replace(kImpactToml, "time_zero = \"neutral\"", "time_zero = \"first_contact\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "time_zero"), "impact.time_zero", "neutral");
  toml = Replace(kRigToml, "application = \"full_service\"", "application = \"emergency\"");
  ExpectFails(Rig(toml), "rig.toml", LineWith(toml, "reduction_kPa"), "brake_rig.reduction_kPa", "service applications only");
  toml = Replace(kImpactToml, "type = \"impact\"", "type = \"crash\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "type ="), "", "\"impact\", \"brake_rig\"");
  toml = Replace(kImpactToml, "[impact]", "[brake_rig]");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "[brake_rig]"), "", "type = \"impact\"");
  // the CSV file named by `data` must exist
  toml = Replace(kImpactToml, "data = \"imp.csv\"", "data = \"nowhere.csv\"");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "data ="), "", "nowhere.csv");
  // a TOML syntax error names its line
  toml = Replace(kImpactToml, "speed_kmh = 7.2", "speed_kmh = = 7.2");
  ExpectFails(Impact(toml), "imp.toml", LineWith(toml, "speed_kmh"), "", "syntax");
}

TEST_F(Measured, CampaignFolder) {
  Impact();
  Rig();
  EXPECT_THROW(ReadCampaign(dir_.string()), InputError);  // no README.md
  Write("README.md", "# test campaign\n");
  const std::vector<MeasuredTest> c = ReadCampaign(dir_.string());
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].id, "imp");
  EXPECT_EQ(c[1].id, "rig");
  try {
    ReadCampaign((dir_ / "missing").string());
    ADD_FAILURE() << "read a missing folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos) << e.what();
  }
}

// ---- the shipped synthetic campaigns --------------------------------------------

double MaxOf(const std::vector<double>& v) { return *std::max_element(v.begin(), v.end()); }
double MinOf(const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); }
double MeanOf(const std::vector<double>& v, std::size_t from, std::size_t to) {
  double s = 0.0;
  for (std::size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

TEST(ShippedCampaigns, ImpactSynthetic) {
  const std::vector<MeasuredTest> tests =
      ReadCampaign(std::string(HAULSIM_SOURCE_DIR) + "/data/measured/impact_synthetic");
  ASSERT_EQ(tests.size(), 3u);
  const double speeds_kmh[] = {5.0, 6.0, 7.0};
  double last_peak = 0.0;
  for (std::size_t k = 0; k < tests.size(); ++k) {
    const MeasuredTest& t = tests[k];
    SCOPED_TRACE(t.id);
    EXPECT_EQ(t.id, "impact_" + std::to_string(static_cast<int>(speeds_kmh[k])) + "kmh");
    EXPECT_EQ(t.type, TestType::kImpact);
    EXPECT_EQ(t.masses_kg, (std::vector<double>{93e3, 93e3}));
    EXPECT_NEAR(t.impact_speed_mps, speeds_kmh[k] / 3.6, 1e-12);
    EXPECT_DOUBLE_EQ(t.sample_rate_Hz, 2000.0);
    EXPECT_EQ(t.time_s.size(), 2401u);
    EXPECT_DOUBLE_EQ(t.time_s.front(), 0.0);
    EXPECT_NEAR(t.duration_s(), 1.2, 1e-12);
    ASSERT_EQ(t.channels.size(), 4u);
    const MeasuredChannel* f = t.Find(Quantity::kCouplerForce);
    const MeasuredChannel* d = t.Find(Quantity::kDeflection);
    const MeasuredChannel* v0 = t.Find(Quantity::kSpeed, 0);
    const MeasuredChannel* v1 = t.Find(Quantity::kSpeed, 1);
    ASSERT_TRUE(f && d && v0 && v1);
    EXPECT_DOUBLE_EQ(f->noise, 5e3);
    // the first samples are inside the slack: the +3 kN offset is removed
    EXPECT_NEAR(MeanOf(f->values, 0, 5), 0.0, 8e3);
    // buff (compression) is negative in haulsim's frame: 0.8 to 2.5 MN, rising with speed
    const double peak = -MinOf(f->values);
    EXPECT_GT(peak, 0.8e6);
    EXPECT_LT(peak, 2.5e6);
    EXPECT_GT(peak, last_peak);
    last_peak = peak;
    EXPECT_LT(MaxOf(f->values), 0.9 * peak);  // the draft rebound is smaller
    // deflection: buff negative, within slack plus travel (176 mm)
    EXPECT_LT(MinOf(d->values), -0.05);
    EXPECT_GT(MinOf(d->values), -0.176);
    // the rear wagon starts at the impact speed, the front one stands
    EXPECT_NEAR(v1->values[0], t.impact_speed_mps, 0.05);
    EXPECT_NEAR(v0->values[0], 0.0, 0.05);
    // momentum is conserved (within the speed noise)
    const std::size_t n = v0->values.size();
    EXPECT_NEAR(MeanOf(v0->values, n - 200, n) + MeanOf(v1->values, n - 200, n), t.impact_speed_mps, 0.02);
  }
}

TEST(ShippedCampaigns, BrakeRigSynthetic) {
  const std::vector<MeasuredTest> tests =
      ReadCampaign(std::string(HAULSIM_SOURCE_DIR) + "/data/measured/brake_rig_synthetic");
  ASSERT_EQ(tests.size(), 3u);
  EXPECT_EQ(tests[0].id, "rig_emergency");
  EXPECT_EQ(tests[1].id, "rig_full_service");
  EXPECT_EQ(tests[2].id, "rig_service_100kPa");
  EXPECT_EQ(tests[2].application, "service");
  for (const MeasuredTest& t : tests) {
    SCOPED_TRACE(t.id);
    const bool emergency = t.application == "emergency";
    const bool partial = t.application == "service";
    EXPECT_EQ(t.type, TestType::kBrakeRig);
    EXPECT_EQ(t.cars, 120);
    EXPECT_DOUBLE_EQ(t.car_length_m, 12.0);
    EXPECT_DOUBLE_EQ(t.reduction_Pa, emergency ? 0.0 : partial ? 100e3 : 170e3);
    EXPECT_DOUBLE_EQ(t.sample_rate_Hz, 50.0);
    EXPECT_EQ(t.time_s.size(), 3001u);
    EXPECT_NEAR(t.duration_s(), 60.0, 1e-9);
    ASSERT_EQ(t.channels.size(), 5u);
    const double p_max = emergency ? 450e3 : partial ? 255e3 : 420e3;
    double last_half = 0.0;
    for (int v : {0, 29, 59, 89, 119}) {
      const MeasuredChannel* p = t.Find(Quantity::kPressure, v);
      ASSERT_NE(p, nullptr) << v;
      EXPECT_DOUBLE_EQ(p->noise, 3e3);
      const std::vector<double>& x = p->values;
      // before the brake signal arrives the cylinder is empty (offsets removed)
      EXPECT_NEAR(x[0], 0.0, 15e3);
      // the end of the record is near the maximum
      EXPECT_NEAR(MeanOf(x, x.size() - 50, x.size()), p_max, 10e3);
      // the rise comes later along the train
      std::size_t half = 0;
      while (half < x.size() && x[half] < 0.5 * p_max) ++half;
      ASSERT_LT(half, x.size());
      EXPECT_GT(t.time_s[half], last_half);
      last_half = t.time_s[half];
    }
    EXPECT_NEAR(MeanOf(t.Find(Quantity::kPressure, 59)->values, 0, 20), 0.0, 3e3);  // its +8 kPa offset is gone
  }
}

}  // namespace
}  // namespace haulsim::io
