// The catalogue of a trip's scalar results: every dataset of a trip file's /summary
// and /energy groups (docs/hdf5.md), with its SI unit, a one-line description, and how
// to get its value from a TripResult. The ones marked `sweep` are the outputs a study
// may store per run in /results/<name> (docs/study.md). Everything that names, writes
// or checks these scalars (the trip writer, the study reader, the sweep runner) reads
// this one table.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "engine/simulation.h"

namespace haulsim::io {

struct OutputSpec {
  const char* name;         // the last part of h5_path; the /results name of a sweep output
  const char* units;        // SI, as the `units` attribute of the dataset
  const char* h5_path;      // in a trip file, e.g. "/summary/max_buff_force"
  const char* description;  // one line
  double (*value)(const TripResult&);
  bool sweep;    // a sweep output (may be listed in a study's `outputs`)
  bool integer;  // stored as int64 in the trip file (indices and counts)
};

// Every /summary and /energy scalar of a trip file, in file order (the sweep outputs
// among them in the order of a study's default `outputs`).
const std::vector<OutputSpec>& TripScalars();
// The sweep outputs only, in the same order.
const std::vector<const OutputSpec*>& SweepOutputs();
// The sweep output of that name, or nullptr.
const OutputSpec* FindSweepOutput(std::string_view name);
// "max_draft_force, max_buff_force, ...": for messages that list what is allowed.
std::string SweepOutputNames();
// The value of a sweep output of a trip; NaN for a name that is not one.
double OutputValue(const TripResult& r, std::string_view name);

}  // namespace haulsim::io
