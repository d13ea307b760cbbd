#include "io/hdf5_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <unistd.h>
#include <string>
#include <vector>

#include "engine/simulation.h"
#include "engine/train_model.h"
#include "io/outputs.h"
#include "io/trip_file.h"

namespace haulsim::io {
namespace {

namespace fs = std::filesystem;

// a fresh path in a per-test temporary directory, removed afterwards
class Hdf5Test : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("haulsim_h5_" + std::string(info->name()) + "_" +
                                        std::to_string(static_cast<long long>(::getpid())));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  fs::path dir_;
};

TEST_F(Hdf5Test, ScalarsVectorsStringsAndAttributesRoundTrip) {
  const std::string path = Path("a.h5");
  const std::string long_text(100000, 'x');
  {
    H5File f(path, H5File::Mode::kCreate);
    f.WriteScalar("/summary/max_draft_force", 1.25e6, "N");
    f.WriteScalarInt("/summary/steps", 123456789012LL, "1");
    f.WriteVector("/a/b/c/v", {1.0, -2.5, 3.75}, "m");
    f.WriteVector("/empty", {}, "m");
    f.WriteVectorInt("/ints", {-1, 0, 7}, "1");
    f.WriteStrings("/train/vehicle_type", {"C80", "HXD1", ""}, "1");
    f.SetAttr("/", "scenario_toml", long_text);
    f.SetAttr("/", "note", "first");
    f.SetAttr("/", "note", "second");  // replaces
    f.SetAttr("/summary", "gain", 0.5);
    f.SetAttr("/a/b/c/v", "comment", "on a dataset");
    EXPECT_THROW(f.WriteScalar("/summary/max_draft_force", 1.0, "N"), Hdf5Error);  // exists
    f.Flush();
  }
  H5File f(path, H5File::Mode::kRead);
  EXPECT_DOUBLE_EQ(f.ReadScalar("/summary/max_draft_force"), 1.25e6);
  EXPECT_DOUBLE_EQ(f.ReadScalar("/summary/steps"), 123456789012.0);
  EXPECT_EQ(f.ReadVector("/a/b/c/v"), (std::vector<double>{1.0, -2.5, 3.75}));
  EXPECT_TRUE(f.ReadVector("/empty").empty());
  EXPECT_EQ(f.Shape("/empty"), (std::vector<std::uint64_t>{0}));
  EXPECT_EQ(f.ReadVector("/ints"), (std::vector<double>{-1.0, 0.0, 7.0}));
  EXPECT_TRUE(f.Shape("/summary/max_draft_force").empty());  // 0-d
  EXPECT_EQ(f.Shape("/train/vehicle_type"), (std::vector<std::uint64_t>{3}));

  EXPECT_EQ(f.ReadAttrString("/", "scenario_toml"), long_text);
  EXPECT_EQ(f.ReadAttrString("/", "note"), "second");
  EXPECT_EQ(f.ReadAttrString("/a/b/c/v", "comment"), "on a dataset");
  EXPECT_EQ(f.ReadAttrString("/summary/max_draft_force", "units"), "N");
  EXPECT_EQ(f.ReadAttrString("/summary/steps", "units"), "1");
  EXPECT_EQ(f.ReadAttrString("/a/b/c/v", "units"), "m");
  EXPECT_EQ(f.ReadAttrString("/empty", "units"), "m");
  EXPECT_EQ(f.ReadAttrString("/ints", "units"), "1");
  EXPECT_EQ(f.ReadAttrString("/train/vehicle_type", "units"), "1");
  EXPECT_THROW(f.ReadAttrString("/summary", "gain"), Hdf5Error);  // not a string

  EXPECT_TRUE(f.Exists("/"));
  EXPECT_TRUE(f.Exists("/a/b"));
  EXPECT_TRUE(f.Exists("/a/b/c/v"));
  EXPECT_FALSE(f.Exists("/a/x/c/v"));
  EXPECT_FALSE(f.Exists("/no/such/path"));
  EXPECT_FALSE(f.Exists("/a/b/c/v/below_a_dataset"));
}

TEST_F(Hdf5Test, ErrorsNameFileAndObject) {
  const std::string path = Path("e.h5");
  {
    H5File f(path, H5File::Mode::kCreate);
    f.WriteScalar("/x", 1.0, "1");
  }
  H5File f(path, H5File::Mode::kRead);
  try {
    f.ReadScalar("/missing/value");
    FAIL() << "no exception";
  } catch (const Hdf5Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("/missing/value"), std::string::npos) << what;
  }
  EXPECT_THROW(f.WriteScalar("/y", 1.0, "1"), Hdf5Error);  // read-only
  EXPECT_THROW(H5File(Path("no_such_dir/f.h5"), H5File::Mode::kCreate), Hdf5Error);
  EXPECT_THROW(H5File(Path("missing.h5"), H5File::Mode::kRead), Hdf5Error);
}

TEST_F(Hdf5Test, RowAppenderWritesChunksAndPartialLastChunk) {
  const std::string path = Path("r.h5");
  constexpr std::size_t kCols = 3, kRows = 12000;  // > 2 chunks of ~128 KiB, last one partial
  constexpr std::size_t kWide = 20000;              // wider than a chunk: one row per chunk
  constexpr std::size_t kZeroColRows = 40000;       // > 2 chunks of rows with 0 columns
  {
    H5File f(path, H5File::Mode::kCreate);
    RowAppender a(f, "/history/position", kCols, "m");
    RowAppender none(f, "/history/none", 4, "N");
    RowAppender zero(f, "/history/coupler_force", 0, "N");
    RowAppender zero_none(f, "/history/zero_none", 0, "N");
    RowAppender wide(f, "/wide", kWide, "1");
    for (std::size_t i = 0; i < kRows; ++i) {
      const double row[kCols] = {static_cast<double>(i), -static_cast<double>(i), 0.5 * static_cast<double>(i)};
      a.Append(row);
    }
    for (std::size_t i = 0; i < kZeroColRows; ++i) zero.Append(nullptr);
    std::vector<double> w(kWide);
    for (std::size_t r = 0; r < 3; ++r) {
      for (std::size_t j = 0; j < kWide; ++j) w[j] = static_cast<double>(r * kWide + j);
      wide.Append(w.data());
    }
    EXPECT_EQ(a.rows(), kRows);
    EXPECT_EQ(zero.rows(), kZeroColRows);
  }
  H5File f(path, H5File::Mode::kRead);
  EXPECT_EQ(f.Shape("/history/position"), (std::vector<std::uint64_t>{kRows, kCols}));
  const std::vector<double> v = f.ReadVector("/history/position");
  ASSERT_EQ(v.size(), kRows * kCols);
  for (std::size_t i = 0; i < kRows; ++i) {
    ASSERT_EQ(v[i * kCols + 0], static_cast<double>(i));
    ASSERT_EQ(v[i * kCols + 1], -static_cast<double>(i));
    ASSERT_EQ(v[i * kCols + 2], 0.5 * static_cast<double>(i));
  }
  EXPECT_EQ(f.Shape("/history/none"), (std::vector<std::uint64_t>{0, 4}));
  EXPECT_EQ(f.Shape("/history/coupler_force"), (std::vector<std::uint64_t>{kZeroColRows, 0}));
  EXPECT_TRUE(f.ReadVector("/history/coupler_force").empty());
  EXPECT_EQ(f.Shape("/history/zero_none"), (std::vector<std::uint64_t>{0, 0}));
  EXPECT_EQ(f.Shape("/wide"), (std::vector<std::uint64_t>{3, kWide}));
  const std::vector<double> wv = f.ReadVector("/wide");
  ASSERT_EQ(wv.size(), 3 * kWide);
  for (std::size_t k = 0; k < wv.size(); ++k) ASSERT_EQ(wv[k], static_cast<double>(k));
  for (const char* p : {"/history/position", "/history/none", "/history/coupler_force", "/wide"})
    EXPECT_FALSE(f.ReadAttrString(p, "units").empty()) << p;
  EXPECT_EQ(f.ReadAttrString("/history/position", "units"), "m");
}

// a short train on level straight track, coasting for one second
TrainModel TinyTrain(std::size_t n) {
  VehicleType wagon;
  wagon.name = "C80";
  std::vector<std::uint16_t> seq(n, 0);
  std::vector<DraftGearParams> gears(n - 1);
  Route route({RoutePoint{0.0, 0.0, 0.0, 20.0}, RoutePoint{10000.0, 0.0, 0.0, 20.0}});
  TrainModel m = AssembleTrain({wagon}, seq, gears, route);
  m.driving.mode = DrivingMode::kNone;
  m.initial.front_position_m = 2000.0;
  m.initial.speed_mps.assign(n, 10.0);
  m.solver.max_time_s = 1.0;
  m.solver.output_interval_s = 0.1;
  Validate(m);
  return m;
}

TEST_F(Hdf5Test, TripFileWriterWithoutCommitLeavesNothing) {
  const std::string path = Path("trip.h5");
  const TrainModel m = TinyTrain(3);
  {
    TripFileWriter w(path, m, TripFileInputs{"a = 1\n", "a = 1\nb = 2\n", "s.toml"});
    RunTrip(m, &w);
    EXPECT_TRUE(fs::exists(path + ".partial"));
    EXPECT_FALSE(fs::exists(path));
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));

  TripFileWriter w(path, m, TripFileInputs{});
  w.Abandon();
  EXPECT_FALSE(fs::exists(path + ".partial"));
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(Hdf5Test, TripFileWriterCommitWritesTheLayout) {
  const std::string path = Path("trip.h5");
  for (const std::size_t n : {std::size_t{3}, std::size_t{1}}) {
    const TrainModel m = TinyTrain(n);
    TripFileWriter w(path, m, TripFileInputs{"a = 1\n", "a = 1\nb = 2\n", "s.toml"});
    const TripResult r = RunTrip(m, &w);
    w.Commit(m, r);
    EXPECT_TRUE(fs::exists(path));
    EXPECT_FALSE(fs::exists(path + ".partial"));

    H5File f(path, H5File::Mode::kRead);
    const std::vector<std::uint64_t> shape = f.Shape("/history/time");
    ASSERT_EQ(shape.size(), 1u);
    EXPECT_EQ(shape[0], 11u);  // t = 0, 0.1, ..., 1.0
    const std::uint64_t T = shape[0];
    EXPECT_EQ(f.Shape("/history/position"), (std::vector<std::uint64_t>{T, n}));
    EXPECT_EQ(f.Shape("/history/brake_cylinder_pressure"), (std::vector<std::uint64_t>{T, n}));
    EXPECT_EQ(f.Shape("/history/coupler_force"), (std::vector<std::uint64_t>{T, n - 1}));
    EXPECT_EQ(f.Shape("/history/coupler_deflection"), (std::vector<std::uint64_t>{T, n - 1}));
    for (const char* p : {"/history/traction_handle", "/history/dynamic_brake_handle", "/history/speed_limit",
                          "/history/lead_front_position", "/history/solver_steps"})
      EXPECT_EQ(f.Shape(p), (std::vector<std::uint64_t>{T})) << p;
    EXPECT_EQ(f.ReadAttrString("/history/acceleration", "units"), "m/s^2");
    EXPECT_EQ(f.ReadVector("/history/time").back(), 1.0);
    EXPECT_DOUBLE_EQ(f.ReadVector("/history/lead_front_position").front(), 2000.0);
    EXPECT_DOUBLE_EQ(f.ReadVector("/history/speed_limit").front(), 20.0);
    // the step counts start at 0, never fall, and end at the trip's total
    const std::vector<double> steps = f.ReadVector("/history/solver_steps");
    EXPECT_EQ(steps.front(), 0.0);
    EXPECT_TRUE(std::is_sorted(steps.begin(), steps.end()));
    EXPECT_EQ(steps.back(), static_cast<double>(r.summary.steps));
    EXPECT_EQ(f.ReadAttrString("/history/solver_steps", "units"), "1");

    const double residual = f.ReadScalar("/energy/balance_residual");
    EXPECT_TRUE(std::isfinite(residual));
    EXPECT_LT(std::abs(residual), 1e-6 * std::max(1.0, r.energy.LargestComponent()));
    EXPECT_EQ(f.ReadAttrString("/energy/balance_residual", "units"), "J");
    EXPECT_EQ(f.ReadScalar("/summary/steps"), static_cast<double>(r.summary.steps));
    // /summary and /energy hold exactly the catalogue's scalars, with its units and values
    std::vector<std::string> written, catalogued;
    for (const char* g : {"/summary", "/energy"})
      for (const std::string& name : f.List(g)) written.push_back(std::string(g) + "/" + name);
    for (const OutputSpec& o : TripScalars()) {
      catalogued.push_back(o.h5_path);
      ASSERT_TRUE(f.Exists(o.h5_path)) << o.h5_path;
      EXPECT_TRUE(f.Shape(o.h5_path).empty()) << o.h5_path << " is a scalar";
      EXPECT_EQ(f.ReadAttrString(o.h5_path, "units"), o.units) << o.h5_path;
      EXPECT_EQ(f.ReadScalar(o.h5_path), o.value(r)) << o.h5_path;
    }
    std::sort(written.begin(), written.end());
    std::sort(catalogued.begin(), catalogued.end());
    EXPECT_EQ(written, catalogued);
    EXPECT_EQ(f.Shape("/envelopes/connection_max_force"), (std::vector<std::uint64_t>{n - 1}));
    EXPECT_EQ(f.Shape("/envelopes/vehicle_max_abs_acceleration"), (std::vector<std::uint64_t>{n}));
    EXPECT_EQ(f.Shape("/train/vehicle_type"), (std::vector<std::uint64_t>{n}));
    EXPECT_EQ(f.ReadVector("/train/is_locomotive"), std::vector<double>(n, 0.0));
    EXPECT_TRUE(f.Exists("/controls/time"));
    // the ledger so far, one series per term: it starts at 0 and ends at /energy
    for (const char* term : {"traction", "dynamic_brake", "propulsion_resistance", "curving_resistance", "air_brake",
                             "gravitational", "kinetic", "draft_gear", "draft_gear_stored"}) {
      const std::string h = std::string("/history/energy/") + term;
      const std::vector<double> e = f.ReadVector(h);
      ASSERT_EQ(e.size(), T) << h;
      EXPECT_EQ(e.front(), 0.0) << h;
      EXPECT_EQ(e.back(), f.ReadScalar(std::string("/energy/") + term)) << h;
      EXPECT_EQ(f.ReadAttrString(h, "units"), "J");
    }
    EXPECT_LT(f.ReadVector("/history/energy/kinetic").back(), 0.0);  // coasting: it slows
    EXPECT_EQ(f.ReadVector("/route/position"), (std::vector<double>{0.0, 10000.0}));
    EXPECT_EQ(f.ReadVector("/route/speed_limit"), (std::vector<double>{20.0, 20.0}));
    EXPECT_FALSE(f.Exists("/locomotives"));  // no locomotive in this train
    EXPECT_EQ(f.ReadAttrString("/", "scenario_toml"), "a = 1\n");
    EXPECT_EQ(f.ReadAttrString("/", "scenario_resolved_toml"), "a = 1\nb = 2\n");
    EXPECT_EQ(f.ReadAttrString("/", "scenario_path"), "s.toml");
    EXPECT_EQ(f.ReadAttrString("/", "haulsim_version"), HAULSIM_VERSION);
    EXPECT_EQ(f.ReadAttrString("/", "trip_status"), TripStatusName(r.status));
    EXPECT_EQ(f.ReadAttrString("/", "created_utc").size(), 20u);
  }
}

TEST_F(Hdf5Test, TripFileWriterThrowsWhenThePartialCannotBeCreated) {
  const TrainModel m = TinyTrain(2);
  const std::string path = Path("no_such_dir/trip.h5");
  try {
    TripFileWriter w(path, m, TripFileInputs{});
    FAIL() << "no exception";
  } catch (const Hdf5Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace haulsim::io
