// Failed runs grouped by reason (src/sweep/failures.h): the number mask, the grouping
// and the report that `sweep`, `merge` and `stats` print.
#include "sweep/failures.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace haulsim::sweep {
namespace {

TEST(Failures, MaskNumbersReplacesNumbersButNotNames) {
  EXPECT_EQ(MaskNumbers("diverged at t = 12.5 s: vehicle 3 acceleration -1.25e+05 m/s^2 (limit = 0.001)"),
            "diverged at t = # s: vehicle # acceleration # m/s^# (limit = #)");
  EXPECT_EQ(MaskNumbers("connection 7 force nan N"), "connection # force # N");
  EXPECT_EQ(MaskNumbers("acceleration -inf, +3, .5"), "acceleration #, #, #");
  // digits inside names stay: another gear or file is another reason
  EXPECT_EQ(MaskNumbers("draft_gears.MT2.buff: mu_static = 0.62; see Wu2014, run_3, sweep.h5"),
            "draft_gears.MT2.buff: mu_static = #; see Wu2014, run_3, sweep.h5");
  EXPECT_EQ(MaskNumbers("infinite information, nano"), "infinite information, nano");
  EXPECT_EQ(MaskNumbers("x - 1e-3 and 2e"), "x - # and #e");
  EXPECT_EQ(MaskNumbers(""), "");
}

TEST(Failures, TallyGroupsByMaskedMessageLargestFirst) {
  const std::vector<double> status = {1, -1, -1, 0, -1, -1, 1, -1, -1, -1, -1, -1};
  const std::vector<std::string> msg = {
      "",
      "diverged at t = 1.5 s: vehicle 3",
      "invalid parameters: mu_static = 0.61",
      "",
      "diverged at t = 2 s: vehicle 40",
      "invalid parameters: mu_static = 0.7",
      "",
      "invalid parameters: mu_static = 0.65",
      "invalid parameters: mu_static = 0.62",
      "invalid parameters: mu_static = 0.69",
      "invalid parameters: mu_static = 0.68",
      "",  // a failed run without a message
  };
  const RunTally t = TallyRuns(status, msg, 5);
  EXPECT_EQ(t.runs, 12u);
  EXPECT_EQ(t.done, 2u);
  EXPECT_EQ(t.pending, 1u);
  EXPECT_EQ(t.failed, 9u);
  ASSERT_EQ(t.groups.size(), 3u);
  EXPECT_EQ(t.groups[0].count, 6u);
  EXPECT_EQ(t.groups[0].key, "invalid parameters: mu_static = #");
  EXPECT_EQ(t.groups[0].example, "invalid parameters: mu_static = 0.61");
  EXPECT_EQ(t.groups[0].first_runs, (std::vector<std::size_t>{2, 5, 7, 8, 9}));
  EXPECT_EQ(t.groups[1].count, 2u);
  EXPECT_EQ(t.groups[1].example, "diverged at t = 1.5 s: vehicle 3");
  EXPECT_EQ(t.groups[1].first_runs, (std::vector<std::size_t>{1, 4}));
  EXPECT_EQ(t.groups[2].count, 1u);
  EXPECT_EQ(t.groups[2].example, "(no message)");
  EXPECT_EQ(t.groups[2].first_runs, (std::vector<std::size_t>{11}));

  EXPECT_EQ(FailureReport(t, 12, "sweep: "),
            "sweep: 9 of 12 runs failed:\n"
            "  6 runs (first: 2, 5, 7, 8, 9): invalid parameters: mu_static = 0.61\n"
            "  2 runs (runs 1, 4): diverged at t = 1.5 s: vehicle 3\n"
            "  1 run (run 11): (no message)\n");
}

TEST(Failures, NoFailureNoReport) {
  const RunTally t = TallyRuns({1, 1, 0}, {});
  EXPECT_EQ(t.failed, 0u);
  EXPECT_TRUE(t.groups.empty());
  EXPECT_EQ(FailureReport(t, 3, "sweep: "), "");
}

TEST(Failures, MessagesMayBeMissing) {
  // files written by other tools can lack /runs/message
  const RunTally t = TallyRuns({-1, -1, 1}, {});
  ASSERT_EQ(t.groups.size(), 1u);
  EXPECT_EQ(t.groups[0].count, 2u);
  EXPECT_EQ(FailureReport(t, 3), "2 of 3 runs failed:\n  2 runs (runs 0, 1): (no message)\n");
}

}  // namespace
}  // namespace haulsim::sweep
