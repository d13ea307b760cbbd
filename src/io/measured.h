// Measured test data for calibration (docs/measured-data.md): a test is a CSV of
// channels with a metadata TOML beside it; a campaign is a folder of tests.
//
// Reading converts every channel to SI, applies its sign convention (haulsim's: coupler
// force > 0 in tension, deflection > 0 in draft) and removes the known sensor offset,
// so calibration compares model and measurement in one frame. Bad data fails with an
// InputError naming the file, the line and the channel.
#pragma once

#include <string>
#include <vector>

namespace haulsim::io {

enum class TestType { kImpact, kBrakeRig };

// What a channel measures.
enum class Quantity {
  kCouplerForce,  // N, + tension (impact tests: the struck connection)
  kDeflection,    // m, + draft (extension)
  kSpeed,         // m/s, of one wagon (`vehicle`)
  kPressure,      // Pa, brake-cylinder pressure of one car (`vehicle`)
};

struct MeasuredChannel {
  std::string name;       // as in the metadata, e.g. "force", "p_car_60"
  Quantity quantity = Quantity::kCouplerForce;
  std::string column;     // CSV column
  std::string unit;       // as written in the metadata (e.g. "kN"); values below are SI
  int vehicle = -1;       // speed and pressure channels: vehicle index from the lead (0)
  double noise = 0.0;     // one standard deviation, SI (0: not known)
  std::vector<double> values;  // SI, signed and offset-corrected, one per sample
  std::string sign;       // the sign convention as written ("" where none applies)
  double offset = 0.0;    // the offset removed, SI, in the CSV's sign (before flipping)
  int meta_line = 0;      // the line of its [[channel]] table in the metadata
};

struct MeasuredTest {
  std::string id;          // the metadata file's stem, e.g. "impact_5kmh"
  std::string meta_path;   // the metadata TOML
  std::string data_path;   // the CSV
  TestType type = TestType::kImpact;
  std::string description;
  double sample_rate_Hz = 0.0;
  std::vector<double> time_s;  // strictly increasing, from the metadata's time column
  std::vector<int> csv_line;   // the CSV file line of each sample (for messages)
  std::string time_channel;    // the name of the time channel
  std::string time_zero;       // "neutral" (impact) or "application" (brake rig)
  std::vector<MeasuredChannel> channels;
  // impact tests: two wagons, the rear one (vehicle 1) running into the standing front
  // one (vehicle 0) at `impact_speed_mps`; t = 0 when the connection is at neutral
  std::vector<double> masses_kg;
  double impact_speed_mps = 0.0;
  // brake-rig tests: `cars` vehicles standing, the application starting at t = 0
  int cars = 0;
  std::string application;       // "full_service" or "emergency"
  double reduction_Pa = 0.0;     // brake-pipe reduction (service applications)
  double car_length_m = 0.0;     // brake-pipe length per car, if given (0: not given)
  double duration_s() const { return time_s.empty() ? 0.0 : time_s.back() - time_s.front(); }
  // The channel of a quantity (and vehicle, for speed and pressure); nullptr if none.
  const MeasuredChannel* Find(Quantity q, int vehicle = -1) const;
};

// Reads one test from its metadata TOML (which names its CSV).
MeasuredTest ReadMeasuredTest(const std::string& meta_path);
// Reads every test of a campaign folder (each *.toml in it), sorted by id.
std::vector<MeasuredTest> ReadCampaign(const std::string& dir);

const char* QuantityName(Quantity q);
// The SI unit a channel's values are held in ("N", "m", "m/s", "Pa").
const char* SiUnit(Quantity q);

}  // namespace haulsim::io
