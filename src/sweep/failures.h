// Failed runs of a sweep, grouped by reason, from /runs/status and /runs/message
// (docs/study.md "Failures"). `sweep`, `merge` and `stats` print this report, and it
// reads the file, so runs finished by an earlier invocation (--resume) count too.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace haulsim::sweep {

// The message with every number (sign, decimals and exponent included; nan and inf
// too) replaced by '#': "diverged at t = 1.5 s: vehicle 3" -> "diverged at t = # s:
// vehicle #". Failures that differ only in their numbers share this key.
std::string MaskNumbers(const std::string& message);

struct FailureGroup {
  std::string key;      // MaskNumbers of the messages
  std::string example;  // the message of the group's first run
  std::size_t count = 0;
  std::vector<std::size_t> first_runs;  // the lowest run ids, at most `shown`
};

struct RunTally {
  std::size_t runs = 0, done = 0, failed = 0, pending = 0;
  std::vector<FailureGroup> groups;  // most runs first; ties: lowest first run first
};

// From a status per run (1 done, -1 failed, 0 pending) and a message per run
// (missing or empty messages are grouped as "(no message)").
RunTally TallyRuns(const std::vector<double>& status, const std::vector<std::string>& messages,
                   std::size_t shown = 5);
// From a sweep file's /runs/status and /runs/message (the message is optional).
RunTally TallyRunsOfFile(const std::string& path, std::size_t shown = 5);

// `prefix` + "K of N runs failed:", then one indented line per group:
// "  9 runs (first: 3, 7, 8, 20, 31): <example message>" (or "(runs 4, 6)",
// "(run 4)" when every run is shown). Empty if nothing failed. `of` is the N.
std::string FailureReport(const RunTally& t, std::size_t of, const std::string& prefix = "");

}  // namespace haulsim::sweep
