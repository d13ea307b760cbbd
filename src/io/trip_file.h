// The trip HDF5 file written by `haulsim run` (docs/hdf5.md).
// Writes to "<path>.partial" and renames into place only when the trip is complete,
// so a failed run never leaves a half-written file where a good one is expected.
#pragma once

#include <memory>
#include <string>

#include "engine/simulation.h"
#include "io/hdf5_file.h"

namespace haulsim::io {

struct TripFileInputs {
  std::string scenario_toml;           // the scenario file text as given
  std::string resolved_scenario_toml;  // the fully resolved scenario (every value in force)
  std::string scenario_path;
};

class TripFileWriter : public TripObserver {
 public:
  TripFileWriter(const std::string& path, const TrainModel& m, const TripFileInputs& inputs);
  // The same layout inside an open file, under `group` (e.g. "/histories/run_3"); Commit
  // flushes but leaves the file open and in place.
  TripFileWriter(H5File& file, const std::string& group, const TrainModel& m, const TripFileInputs& inputs);
  ~TripFileWriter() override;  // removes the partial file unless Commit() succeeded
  void OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) override;
  // Writes summary, energy, envelopes and controls, closes and renames into place.
  void Commit(const TrainModel& m, const TripResult& r);
  // Discards the partial file.
  void Abandon();

 private:
  void Init(const TrainModel& m, const TripFileInputs& inputs);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace haulsim::io
