// End-to-end checks of `haulsim sweep` through the real binary: thread-count
// independence, kill -9 and --resume (also repeated kills inside the writer's folds,
// and Ctrl-C), failed runs, refused resumes, replay of a run with
// `haulsim run --from-sweep`, and study-file errors.
//
// Every study uses the real base scenario studies/emergency_stop/dp.toml (by absolute
// path) with a shortened, coarsely sampled trip: 3 to 14 full runs, or 1500 to 3000
// runs of a 2 s trip (a third of them invalid) where many fast runs are needed. Each
// test takes well under a minute on 2 cores.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <random>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "io/hdf5_file.h"
#include "io/outputs.h"

namespace {
namespace fs = std::filesystem;
using haulsim::io::H5File;

const std::string kBinary = HAULSIM_BINARY;
const std::string kBase = std::string(HAULSIM_SOURCE_DIR) + "/studies/emergency_stop/dp.toml";

// The common head of every study: the base scenario, a 120 s trip sampled every 5 s.
std::string Head(int seed = 7) {
  return "scenario = \"" + kBase +
         "\"\n"
         "set = [\"solver.max_time_s=120\", \"solver.output_interval_s=5\"]\n"
         "seed = " +
         std::to_string(seed) + "\n";
}

const char* kSlackParam =
    "[[parameter]]\n"
    "name = \"slack\"\n"
    "path = \"draft_gears.MT2.slack_mm\"\n"
    "distribution = \"uniform\"\n"
    "min = 5.0\n"
    "max = 25.0\n";
const char* kDelayParam =
    "[[parameter]]\n"
    "name = \"dp_delay\"\n"
    "path = \"air_brake.dp_delay_s\"\n"
    "distribution = \"uniform\"\n"
    "min = 0.0\n"
    "max = 3.0\n";
const char* kPreloadPerConnection =
    "[[parameter]]\n"
    "name = \"preload\"\n"
    "path = \"draft_gears.MT2.draft.preload_kN\"\n"
    "per = \"connection\"\n"
    "distribution = \"truncated_normal\"\n"
    "mean = 200.0\n"
    "std = 60.0\n"
    "min = 50.0\n"
    "max = 350.0\n";
const char* kLayoutParam =
    "[[parameter]]\n"
    "name = \"layout\"\n"
    "path = \"consist.layout\"\n"
    "values = [\"2L+54W+2L+54W\", \"2L+108W+2L\"]\n";

struct Result {
  int rc = -1;  // exit status, or 128 + signal
  std::string out, err;
};

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// Everything a sweep file holds that must be reproducible.
struct SweepData {
  std::vector<double> design;
  std::vector<std::uint64_t> design_shape;
  std::vector<double> status;
  std::vector<std::string> messages;
  std::vector<std::string> layout;
  std::map<std::string, std::vector<double>> results;
  std::string hash;
};

SweepData ReadSweep(const std::string& path) {
  SweepData d;
  H5File f(path, H5File::Mode::kRead);
  d.design = f.ReadVector("/design/values");
  d.design_shape = f.Shape("/design/values");
  d.status = f.ReadVector("/runs/status");
  d.messages = f.ReadStrings("/runs/message");
  if (f.Exists("/design/layout")) d.layout = f.ReadStrings("/design/layout");
  for (const haulsim::io::OutputSpec* o : haulsim::io::SweepOutputs())
    if (f.Exists(std::string("/results/") + o->name)) d.results[o->name] = f.ReadVector(std::string("/results/") + o->name);
  d.hash = f.ReadAttrString("/", "study_hash");
  return d;
}

// Bit-identical, except that any NaN equals any NaN.
::testing::AssertionResult SameValues(const std::string& what, const std::vector<double>& a,
                                      const std::vector<double>& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << what << ": sizes differ (" << a.size() << " vs " << b.size() << ")";
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (std::isnan(a[i]) && std::isnan(b[i])) continue;
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0)
      return ::testing::AssertionFailure() << what << "[" << i << "] differs: " << std::hexfloat << a[i] << " vs "
                                           << b[i];
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult SameStrings(const std::string& what, const std::vector<std::string>& a,
                                       const std::vector<std::string>& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << what << ": sizes differ (" << a.size() << " vs " << b.size() << ")";
  std::size_t n = 0;
  std::ostringstream os;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i] == b[i]) continue;
    if (n++ < 3) os << "\n  " << what << "[" << i << "]: \"" << a[i] << "\" vs \"" << b[i] << "\"";
  }
  if (n == 0) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << n << " element(s) of " << what << " differ:" << os.str();
}

void ExpectSameSweep(const SweepData& a, const SweepData& b) {
  EXPECT_EQ(a.design_shape, b.design_shape);
  EXPECT_TRUE(SameValues("/design/values", a.design, b.design));
  EXPECT_TRUE(SameValues("/runs/status", a.status, b.status));
  EXPECT_TRUE(SameStrings("/runs/message", a.messages, b.messages));
  EXPECT_TRUE(SameStrings("/design/layout", a.layout, b.layout));
  EXPECT_EQ(a.hash, b.hash);
  ASSERT_EQ(a.results.size(), b.results.size());
  for (const auto& [name, v] : a.results) {
    ASSERT_TRUE(b.results.count(name)) << name;
    EXPECT_TRUE(SameValues("/results/" + name, v, b.results.at(name)));
  }
}

// The journal's record format (src/sweep/runner.cc): a header line, then one line per
// finished run, "R <run> <status> <n> <outputs...> <message> <checksum>", the checksum
// being the decimal FNV-1a of everything before its separating space.
std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

// The runs of the valid records of a journal (complete lines with a good checksum),
// with repeats; `bad` counts complete lines that are not valid records.
std::vector<std::size_t> JournalRuns(const std::string& path, std::size_t* bad = nullptr) {
  std::vector<std::size_t> runs;
  if (bad) *bad = 0;
  const std::string text = ReadText(path);
  std::size_t a = 0;
  bool first = true;
  while (a < text.size()) {
    const std::size_t nl = text.find('\n', a);
    if (nl == std::string::npos) break;  // a torn last line
    const std::string line = text.substr(a, nl - a);
    a = nl + 1;
    if (first) {
      first = false;
      continue;  // header
    }
    const std::size_t sp = line.rfind(' ');
    const bool ok = line.rfind("R ", 0) == 0 && sp != std::string::npos &&
                    std::to_string(Fnv1a(line.substr(0, sp))) == line.substr(sp + 1);
    if (ok)
      runs.push_back(std::stoul(line.substr(2)));
    else if (bad)
      ++*bad;
  }
  return runs;
}

std::size_t Distinct(const std::vector<std::size_t>& v) { return std::set<std::size_t>(v.begin(), v.end()).size(); }

// "sweep: 14 runs (lhs, seed 7), 5 already done, 9 to run on 2 thread(s)"
bool ParseStart(const std::string& err, std::size_t* total, std::size_t* already, std::size_t* to_run) {
  static const std::regex re(R"(sweep: (\d+) runs \([a-z_]+, seed \d+\), (\d+) already done, (\d+) to run)");
  std::smatch m;
  if (!std::regex_search(err, m, re)) return false;
  *total = std::stoul(m[1]);
  *already = std::stoul(m[2]);
  *to_run = std::stoul(m[3]);
  return true;
}

// "sweep: 9 run(s) in 8.1 s ..."
bool ParseRan(const std::string& err, std::size_t* ran) {
  static const std::regex re(R"(sweep: (\d+) run\(s\) in )");
  std::smatch m;
  if (!std::regex_search(err, m, re)) return false;
  *ran = std::stoul(m[1]);
  return true;
}

bool Contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

class SweepTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::is_regular_file(kBinary)) << kBinary;
    ASSERT_TRUE(fs::is_regular_file(kBase)) << kBase;
    const char* tmp = std::getenv("TMPDIR");
    std::string templ = std::string(tmp && *tmp ? tmp : "/tmp") + "/haulsim_sweep_test.XXXXXX";
    ASSERT_NE(mkdtemp(templ.data()), nullptr);
    dir_ = templ;
  }
  void TearDown() override {
    if (HasFailure())
      std::cerr << "[ kept ] " << dir_ << "\n";
    else
      fs::remove_all(dir_);
  }

  std::string P(const std::string& name) const { return dir_ + "/" + name; }

  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(P(name)) << text;
    return P(name);
  }

  // Starts the binary with `args`, stdout and stderr into files; returns its pid.
  pid_t Start(const std::vector<std::string>& args, const std::string& tag) {
    const std::string out = P(tag + ".stdout"), err = P(tag + ".stderr");
    const pid_t pid = fork();
    if (pid == 0) {
      const int fo = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int fe = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fo, 1);
      dup2(fe, 2);
      if (chdir(dir_.c_str()) != 0) _exit(126);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(kBinary.c_str()));
      for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execv(kBinary.c_str(), argv.data());
      _exit(127);
    }
    return pid;
  }

  static int Status(int ws) { return WIFEXITED(ws) ? WEXITSTATUS(ws) : 128 + WTERMSIG(ws); }

  Result Collect(pid_t pid, const std::string& tag, int ws) {
    Result r;
    r.rc = Status(ws);
    r.out = ReadText(P(tag + ".stdout"));
    r.err = ReadText(P(tag + ".stderr"));
    (void)pid;
    return r;
  }

  Result Run(const std::vector<std::string>& args) {
    const std::string tag = "cmd" + std::to_string(++n_cmd_);
    const pid_t pid = Start(args, tag);
    int ws = 0;
    waitpid(pid, &ws, 0);
    return Collect(pid, tag, ws);
  }

  std::string dir_;
  int n_cmd_ = 0;
};

// ---- a. thread count ---------------------------------------------------------------

TEST_F(SweepTest, OneAndTwoThreadsGiveBitIdenticalFiles) {
  const std::string study = Write("study.toml", Head() +
                                                    "design = \"lhs\"\n"
                                                    "samples = 10\n" +
                                                    kSlackParam + kDelayParam + kPreloadPerConnection + kLayoutParam);
  const Result r1 = Run({"sweep", study, "-o", P("t1.h5"), "--threads", "1"});
  ASSERT_EQ(r1.rc, 0) << r1.err;
  const Result r2 = Run({"sweep", study, "-o", P("t2.h5"), "--threads", "2"});
  ASSERT_EQ(r2.rc, 0) << r2.err;
  const SweepData a = ReadSweep(P("t1.h5")), b = ReadSweep(P("t2.h5"));
  ASSERT_EQ(a.status.size(), 10u);
  ASSERT_EQ(a.design_shape, (std::vector<std::uint64_t>{10, 4}));
  EXPECT_EQ(a.results.size(), haulsim::io::SweepOutputs().size()) << "default outputs: all of them";
  for (double s : a.status) EXPECT_EQ(s, 1.0);
  for (const auto& [name, v] : a.results)
    for (double x : v) EXPECT_TRUE(std::isfinite(x)) << name;
  ExpectSameSweep(a, b);
  EXPECT_FALSE(fs::exists(P("t1.h5.journal"))) << "the journal of a finished sweep is removed";
  EXPECT_FALSE(fs::exists(P("t2.h5.journal")));
  // the per-connection column holds the mean of the draws: inside the bounds, not all equal
  std::set<double> means;
  for (std::size_t r = 0; r < 10; ++r) {
    const double m = a.design[r * 4 + 2];
    EXPECT_GE(m, 50.0);
    EXPECT_LE(m, 350.0);
    means.insert(m);
  }
  EXPECT_EQ(means.size(), 10u);
  // the same study again gives the same file (no hidden state such as time or pid)
  const Result r3 = Run({"sweep", study, "-o", P("t1.h5"), "--threads", "2", "--overwrite"});
  ASSERT_EQ(r3.rc, 0) << r3.err;
  ExpectSameSweep(a, ReadSweep(P("t1.h5")));
}

// ---- b. kill -9 and --resume ---------------------------------------------------------

class KillTest : public SweepTest {
 protected:
  // Starts `args`, waits `sleep_s` and until the journal holds more than
  // `min_records` valid records, then kills it with SIGKILL. Returns false if the
  // command finished first (its exit status in *rc).
  bool KillMidway(const std::vector<std::string>& args, const std::string& tag, double sleep_s,
                  std::size_t min_records, int* rc = nullptr) {
    const pid_t pid = Start(args, tag);
    const auto t0 = std::chrono::steady_clock::now();
    int ws = 0;
    for (;;) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      if (waitpid(pid, &ws, WNOHANG) == pid) {
        if (rc) *rc = Status(ws);
        return false;
      }
      const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (el >= sleep_s && fs::exists(journal_) && JournalRuns(journal_).size() > min_records) break;
      if (el > 120) break;
    }
    kill(pid, SIGKILL);
    waitpid(pid, &ws, 0);
    if (!WIFSIGNALED(ws)) {  // it exited between the last look and the kill
      if (rc) *rc = Status(ws);
      return false;
    }
    EXPECT_EQ(WTERMSIG(ws), SIGKILL) << tag;
    return true;
  }

  // After a kill that found the journal gone: deleting the journal is the last thing a
  // sweep does to its files, after every run, history and statistic is in the file,
  // so the kill landed between that and the exit. Then the file must be whole.
  bool KilledAfterTheEnd(const std::string& tag, const SweepData& want) {
    if (fs::exists(journal_)) return false;
    std::cerr << tag << ": the kill landed after the sweep had finished its files\n";
    ExpectSameSweep(ReadSweep(out_), want);
    return true;
  }

  // After a kill: the journal holds each finished run once and no damaged record, every
  // run the HDF5 file has committed is in the journal with its final results, and the
  // file is readable (or resume has to rebuild it: *readable = false).
  void CheckAfterKill(const std::string& tag, const SweepData& want, bool* readable) {
    std::size_t bad = 0;
    const std::vector<std::size_t> runs = JournalRuns(journal_, &bad);
    const std::size_t total = want.status.size();
    EXPECT_EQ(bad, 0u) << tag << ": the journal has a damaged record (that finished run is lost):\n"
                       << ReadText(journal_).substr(0, 4000);
    EXPECT_EQ(Distinct(runs), runs.size()) << tag << ": a run is in the journal twice (recomputed)";
    for (std::size_t r : runs) EXPECT_LT(r, total);
    *readable = false;
    try {
      const SweepData d = ReadSweep(out_);
      *readable = true;
      const std::set<std::size_t> in_journal(runs.begin(), runs.end());
      ASSERT_EQ(d.status.size(), total);
      std::vector<std::string> got_msg(total), want_msg(total);  // of the committed runs
      for (std::size_t r = 0; r < total; ++r) {
        if (d.status[r] == 0.0) continue;
        EXPECT_TRUE(in_journal.count(r)) << tag << ": run " << r << " committed but not journaled";
        EXPECT_EQ(d.status[r], want.status[r]) << tag << ": run " << r;
        got_msg[r] = d.messages[r];
        want_msg[r] = want.messages[r];
        for (const auto& [name, v] : d.results)
          EXPECT_TRUE(SameValues(tag + ": committed run " + std::to_string(r) + " " + name, {v[r]},
                                 {want.results.at(name)[r]}));
      }
      EXPECT_TRUE(SameStrings(tag + ": committed /runs/message", got_msg, want_msg));
      EXPECT_TRUE(SameValues(tag + ": /design/values", d.design, want.design));
    } catch (const haulsim::io::Hdf5Error& e) {
      std::cerr << tag << ": " << out_ << " is unreadable after the kill (" << e.what() << ")\n";
    }
    EXPECT_FALSE(fs::exists(out_ + ".partial")) << "the skeleton is renamed into place before any run starts";
  }

  // Checks a resume's start line against the journal it found; returns the runs it
  // had to do.
  std::size_t CheckResumeStart(const std::string& err, std::size_t total, std::size_t journaled) {
    std::size_t t = 0, already = 0, to_run = 0;
    EXPECT_TRUE(ParseStart(err, &t, &already, &to_run)) << err;
    EXPECT_EQ(t, total) << err;
    EXPECT_EQ(already, journaled) << "the resume did not take every journaled run: " << err;
    EXPECT_EQ(to_run, total - journaled) << err;
    return to_run;
  }

  std::string out_, journal_;
};

TEST_F(KillTest, KillNineThenResumeEqualsAnUninterruptedSweep) {
  const std::size_t total = 14;
  const std::string study = Write("study.toml", Head(11) + "design = \"lhs\"\nsamples = " + std::to_string(total) +
                                                    "\n" + kSlackParam + kDelayParam + kLayoutParam);
  const auto ref_start = std::chrono::steady_clock::now();
  const Result ref = Run({"sweep", study, "-o", P("ref.h5"), "--threads", "2"});
  // the kills below fall at fractions of this sweep's own duration, so that they land
  // mid-sweep however fast the machine and the build are
  const double ref_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - ref_start).count();
  ASSERT_EQ(ref.rc, 0) << ref.err;
  const SweepData want = ReadSweep(P("ref.h5"));
  ASSERT_EQ(want.status.size(), total);

  const unsigned seed = std::random_device{}();
  std::mt19937 gen(seed);
  std::cerr << "random seed " << seed << ", the uninterrupted sweep took " << ref_s << " s\n";
  out_ = P("k.h5");
  journal_ = out_ + ".journal";

  // kill 1, mid-sweep, after a random 20 to 60 % of the uninterrupted sweep's time
  // (and at least one finished run)
  const double sleep1 = std::uniform_real_distribution<double>(0.2 * ref_s, 0.6 * ref_s)(gen);
  std::cerr << "kill 1 after " << sleep1 << " s\n";
  ASSERT_TRUE(KillMidway({"sweep", study, "-o", out_, "--threads", "2"}, "run1", sleep1, 0))
      << "the sweep finished within " << sleep1 << " s: the test needs more runs";
  ASSERT_TRUE(fs::exists(out_));
  ASSERT_TRUE(fs::exists(journal_));
  bool readable = false;
  CheckAfterKill("after kill 1", want, &readable);
  const std::size_t done1 = Distinct(JournalRuns(journal_));
  ASSERT_GT(done1, 0u);
  ASSERT_LT(done1, total) << "nothing was left to resume";

  // a resume with another seed is refused and touches nothing
  {
    const std::string j0 = ReadText(journal_), h0 = ReadText(out_);
    const Result bad = Run({"sweep", study, "-o", out_, "--resume", "--set", "seed=12", "--threads", "2"});
    EXPECT_EQ(bad.rc, 2) << bad.err;
    EXPECT_TRUE(Contains(bad.err, "different study or seed")) << bad.err;
    EXPECT_EQ(ReadText(journal_), j0) << "a refused resume changed the journal";
    EXPECT_EQ(ReadText(out_), h0) << "a refused resume changed the sweep file";
  }

  // resume 1, killed again after a random 10 to 40 % of that time (unless it finishes
  // first)
  const double sleep2 = std::uniform_real_distribution<double>(0.1 * ref_s, 0.4 * ref_s)(gen);
  std::cerr << "kill 2 after " << sleep2 << " s\n";
  int rc1 = -1;
  const bool killed2 = KillMidway({"sweep", study, "-o", out_, "--threads", "2", "--resume"}, "resume1", sleep2,
                                  JournalRuns(journal_).size(), &rc1);
  const std::string err1 = ReadText(P("resume1.stderr"));
  CheckResumeStart(err1, total, done1);
  if (!readable) { EXPECT_TRUE(Contains(err1, "rebuilding")) << err1; }
  if (!killed2) {
    EXPECT_EQ(rc1, 0) << err1;
    std::size_t ran = 0;
    EXPECT_TRUE(ParseRan(err1, &ran)) << err1;
    EXPECT_EQ(ran, total - done1) << "a completed run was recomputed";
  } else if (!KilledAfterTheEnd("resume1", want)) {
    CheckAfterKill("after kill 2", want, &readable);
    const std::size_t done2 = Distinct(JournalRuns(journal_));
    EXPECT_GE(done2, done1);
    // resume 2, to the end
    const Result res2 = Run({"sweep", study, "-o", out_, "--threads", "2", "--resume"});
    ASSERT_EQ(res2.rc, 0) << res2.err;
    CheckResumeStart(res2.err, total, done2);
    std::size_t ran = 0;
    ASSERT_TRUE(ParseRan(res2.err, &ran)) << res2.err;
    EXPECT_EQ(ran, total - done2) << "a completed run was recomputed";
    if (!readable) { EXPECT_TRUE(Contains(res2.err, "rebuilding")) << res2.err; }
  }
  EXPECT_FALSE(fs::exists(journal_)) << "the journal of a finished sweep is removed";
  ExpectSameSweep(ReadSweep(out_), want);

  // resuming a finished sweep runs nothing and changes nothing
  const Result again = Run({"sweep", study, "-o", out_, "--threads", "2", "--resume"});
  ASSERT_EQ(again.rc, 0) << again.err;
  CheckResumeStart(again.err, total, total);
  ExpectSameSweep(ReadSweep(out_), want);
}

// Buff-side friction and wedge angle drawn together: each is valid alone at both ends
// of its range, but about a third of the pairs have mu >= tan(angle), which Eq. (1)
// does not allow, so those runs fail with a message.
const std::string kFrictionParams =
    "[[parameter]]\npath = \"draft_gears.MT2.buff.mu_static\"\nmin = 0.3\nmax = 0.57\n"
    "[[parameter]]\npath = \"draft_gears.MT2.buff.wedge_angle_deg\"\nmin = 20.0\nmax = 34.0\n";

TEST_F(KillTest, RepeatedKillsWhileTheWriterFoldsLoseNothing) {
  // Many fast runs (a 2 s trip, and a third of the draws invalid, with a message), so
  // the writer folds records into the HDF5 file all the time and some of the 20 to 40
  // kills land inside folds.
  const std::size_t total = 3000;
  const std::string study = Write("study.toml",
                                  "scenario = \"" + kBase +
                                      "\"\nset = [\"solver.max_time_s=2\", \"solver.output_interval_s=1\"]\n"
                                      "seed = 3\ndesign = \"monte_carlo\"\nsamples = " +
                                      std::to_string(total) +
                                      "\noutputs = [\"max_buff_force\", \"max_draft_force\", \"kinetic\"]\n" +
                                      kFrictionParams +
                                      kDelayParam);
  const Result ref = Run({"sweep", study, "-o", P("ref.h5"), "--threads", "2", "-q"});
  ASSERT_EQ(ref.rc, 3) << "runs failed: exit 3; " << ref.err;
  const SweepData want = ReadSweep(P("ref.h5"));
  ASSERT_EQ(want.status.size(), total);

  const unsigned seed = std::random_device{}();
  std::mt19937 gen(seed);
  std::cerr << "random seed " << seed << "\n";
  out_ = P("k.h5");
  journal_ = out_ + ".journal";
  std::size_t journaled = 0, kills = 0, unreadable = 0;
  bool readable = true, finished = false;
  for (int round = 0; round < 40 && !finished; ++round) {
    const std::string tag = "round" + std::to_string(round);
    std::vector<std::string> args = {"sweep", study, "-o", out_, "--threads", "2"};
    if (round > 0) args.push_back("--resume");
    const double sleep_s = std::uniform_real_distribution<double>(0.1, 0.8)(gen);
    int rc = -1;
    const bool killed = KillMidway(args, tag, sleep_s, journaled, &rc);
    const std::string err = ReadText(P(tag + ".stderr"));
    if (round > 0) {
      CheckResumeStart(err, total, journaled);
      if (!readable) { EXPECT_TRUE(Contains(err, "rebuilding")) << tag << ": " << err; }
    }
    if (!killed) {
      ASSERT_EQ(rc, 3) << tag << ": the file holds failed runs: " << err;
      std::size_t ran = 0;
      ASSERT_TRUE(ParseRan(err, &ran)) << err;
      EXPECT_EQ(ran, total - journaled) << "a completed run was recomputed";
      finished = true;
      break;
    }
    if (KilledAfterTheEnd(tag, want)) {
      finished = true;
      break;
    }
    ++kills;
    CheckAfterKill(tag, want, &readable);
    unreadable += !readable;
    journaled = Distinct(JournalRuns(journal_));
    if (HasFailure()) break;  // report the first damage once, then see whether a resume repairs it
    if (round == 1) {
      // a lost sweep file: the next resume rebuilds it from the design and the journal
      fs::remove(out_);
      readable = true;  // (nothing to report as unreadable)
    }
  }
  std::cerr << kills << " kills, " << unreadable << " left the HDF5 file unreadable\n";
  if (!finished) {
    const Result last = Run({"sweep", study, "-o", out_, "--threads", "2", "--resume"});
    ASSERT_EQ(last.rc, 3) << "the final resume: the file holds failed runs: " << last.err;
    CheckResumeStart(last.err, total, journaled);
    if (!readable) { EXPECT_TRUE(Contains(last.err, "rebuilding")) << last.err; }
  }
  EXPECT_GT(kills, 0u);
  EXPECT_FALSE(fs::exists(journal_));
  ExpectSameSweep(ReadSweep(out_), want);
}

TEST_F(KillTest, InterruptThenResume) {
  // Ctrl-C: the runs in flight finish, the file is consistent, exit 130; --resume
  // completes it
  const std::size_t total = 1500;
  const std::string study = Write("study.toml",
                                  "scenario = \"" + kBase +
                                      "\"\nset = [\"solver.max_time_s=2\", \"solver.output_interval_s=1\"]\n"
                                      "seed = 4\ndesign = \"lhs\"\nsamples = " +
                                      std::to_string(total) +
                                      "\noutputs = [\"max_buff_force\", \"stopping_distance\"]\n" +
                                      kFrictionParams);
  const Result ref = Run({"sweep", study, "-o", P("ref.h5"), "--threads", "2", "-q"});
  ASSERT_EQ(ref.rc, 3) << "runs failed: exit 3; " << ref.err;
  const SweepData want = ReadSweep(P("ref.h5"));
  out_ = P("i.h5");
  journal_ = out_ + ".journal";
  const pid_t pid = Start({"sweep", study, "-o", out_, "--threads", "2"}, "int");
  for (int k = 0; k < 1000 && !(fs::exists(journal_) && JournalRuns(journal_).size() > 10); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  kill(pid, SIGINT);
  int ws = 0;
  waitpid(pid, &ws, 0);
  const std::string err = ReadText(P("int.stderr"));
  ASSERT_EQ(Status(ws), 130) << err;
  EXPECT_TRUE(Contains(err, "interrupted")) << err;
  EXPECT_TRUE(Contains(err, "--resume")) << err;
  // after an orderly stop the file holds exactly the journaled runs
  const SweepData d = ReadSweep(out_);
  const std::vector<std::size_t> runs = JournalRuns(journal_);
  const std::set<std::size_t> in_journal(runs.begin(), runs.end());
  ASSERT_LT(in_journal.size(), total) << "the sweep finished before the interrupt";
  for (std::size_t r = 0; r < total; ++r) EXPECT_EQ(d.status[r] != 0.0, in_journal.count(r) == 1) << "run " << r;
  const Result res = Run({"sweep", study, "-o", out_, "--threads", "2", "--resume"});
  ASSERT_EQ(res.rc, 3) << "the file holds failed runs: " << res.err;
  CheckResumeStart(res.err, total, in_journal.size());
  ExpectSameSweep(ReadSweep(out_), want);
}

TEST_F(SweepTest, ResumeAfterTheBaseScenarioChangedIsRefused) {
  // The base scenario is part of the study: resuming after it was edited would mix
  // runs of two different trains in one file.
  const fs::path src = HAULSIM_SOURCE_DIR;
  fs::create_directories(P("studies"));
  fs::create_directories(P("data"));
  fs::copy(src / "studies/emergency_stop", P("studies/emergency_stop"), fs::copy_options::recursive);
  fs::copy(src / "data/vehicles", P("data/vehicles"), fs::copy_options::recursive);
  const std::string base = P("studies/emergency_stop/dp.toml");
  const std::string study =
      Write("study.toml", "scenario = \"" + base +
                              "\"\nset = [\"solver.max_time_s=120\", \"solver.output_interval_s=5\"]\n"
                              "design = \"lhs\"\nsamples = 3\n" + kSlackParam);
  const std::string out = P("b.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  std::string text = ReadText(base);
  const std::size_t at = text.find("speed_kmh = 80.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 16, "speed_kmh = 60.0");
  std::ofstream(base) << text;
  const Result res = Run({"sweep", study, "-o", out, "--resume"});
  EXPECT_EQ(res.rc, 2) << res.err;
  EXPECT_TRUE(Contains(res.err, "different study")) << res.err;
}

// ---- c. failed runs ---------------------------------------------------------------------

// Eq. (1) needs mu < tan(wedge angle). Each parameter alone stays valid at both ends
// of its range (the study passes the up-front check: mu 0.57 < tan 30 deg = 0.577,
// angle 24 deg with the nominal mu 0.36), but a grid over both pairs high friction
// with small angles: those runs fail when their model is built.
std::string FrictionStudy(const std::string& on_failure) {
  return Head(5) +
         "design = \"grid\"\n"
         "grid_levels = 3\n"
         "on_failure = \"" +
         on_failure +
         "\"\n"
         "outputs = [\"max_buff_force\", \"max_draft_force\", \"stopping_distance\"]\n"
         "[[parameter]]\n"
         "name = \"mu\"\n"
         "path = \"draft_gears.MT2.buff.mu_static\"\n"
         "distribution = \"uniform\"\n"
         "min = 0.3\n"
         "max = 0.57\n"
         "[[parameter]]\n"
         "name = \"angle\"\n"
         "path = \"draft_gears.MT2.buff.wedge_angle_deg\"\n"
         "distribution = \"uniform\"\n"
         "min = 24.0\n"
         "max = 34.0\n";
}

TEST_F(SweepTest, InvalidRunsAreRecordedAndTheOthersComplete) {
  const std::string study = Write("study.toml", FrictionStudy("continue"));
  const Result r = Run({"sweep", study, "-o", P("f.h5"), "--threads", "2"});
  ASSERT_EQ(r.rc, 3) << "some runs failed: exit 3; " << r.err;
  const SweepData d = ReadSweep(P("f.h5"));
  ASSERT_EQ(d.status.size(), 9u);
  ASSERT_EQ(d.results.size(), 3u);
  int failed = 0, ok = 0;
  for (std::size_t k = 0; k < 9; ++k) {
    const double mu = d.design[k * 2], angle = d.design[k * 2 + 1];
    SCOPED_TRACE("run " + std::to_string(k) + " mu_static " + std::to_string(mu) + " angle " + std::to_string(angle));
    if (mu >= std::tan(angle * M_PI / 180.0)) {
      ++failed;
      EXPECT_EQ(d.status[k], -1.0);
      EXPECT_TRUE(Contains(d.messages[k], "mu_static")) << d.messages[k];
      EXPECT_TRUE(Contains(d.messages[k], "wedge_angle")) << d.messages[k];
      for (const auto& [name, v] : d.results) EXPECT_TRUE(std::isnan(v[k])) << name;
    } else {
      ++ok;
      EXPECT_EQ(d.status[k], 1.0);
      EXPECT_EQ(d.messages[k], "");
      for (const auto& [name, v] : d.results) EXPECT_TRUE(std::isfinite(v[k])) << name;
    }
  }
  EXPECT_EQ(failed, 2);  // mu 0.57 with 24 and 29 deg (tan 0.445, 0.554)
  EXPECT_EQ(ok, 7);
  EXPECT_TRUE(Contains(r.err, std::to_string(failed) + " failed of 9 done")) << r.err;
  EXPECT_TRUE(Contains(r.err, "sweep: " + std::to_string(failed) + " of 9 runs failed:\n")) << r.err;
  EXPECT_FALSE(fs::exists(P("f.h5.journal")));
  // the file is complete: statistics over the done runs
  H5File f(P("f.h5"), H5File::Mode::kRead);
  EXPECT_EQ(f.ReadScalar("/statistics/max_buff_force/n"), static_cast<double>(ok));
}

// A range that reaches past the rule at one end is refused before any run.
TEST_F(SweepTest, ARuleBrokenAtAnEndOfTheRangeIsRefusedUpFront) {
  std::string text = FrictionStudy("continue");
  text.replace(text.find("max = 0.57"), 10, "max = 0.70");
  const std::string study = Write("study.toml", text);
  const Result r = Run({"sweep", study, "-o", P("r.h5")});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "parameter[1] (mu) draft_gears.MT2.buff.mu_static = 0.7")) << r.err;
  EXPECT_TRUE(Contains(r.err, "tan(wedge_angle_deg)")) << r.err;
  EXPECT_FALSE(fs::exists(P("r.h5")));
  EXPECT_FALSE(fs::exists(P("r.h5.journal")));
}

TEST_F(SweepTest, OnFailureAbortExitsThree) {
  const std::string study = Write("study.toml", FrictionStudy("abort"));
  const Result r = Run({"sweep", study, "-o", P("a.h5"), "--threads", "2"});
  EXPECT_EQ(r.rc, 3) << r.err;
  EXPECT_TRUE(Contains(r.err, "on_failure = \"abort\"")) << r.err;
  EXPECT_TRUE(Contains(r.err, "mu_static")) << r.err;
  EXPECT_TRUE(Contains(r.err, " of 9 runs failed:\n")) << "the failures found so far, by reason: " << r.err;
  // the file is readable and records the failure that stopped it
  const SweepData d = ReadSweep(P("a.h5"));
  int failed = 0;
  for (double s : d.status) failed += s == -1.0;
  EXPECT_GE(failed, 1);
}

// Two reasons to fail on a 5 x 2 grid: mu_static above tan(30 deg) makes an invalid
// draft gear (6 runs), and a tiny solver.max_abs_acceleration_mps2 makes the trip
// "diverge" at its first step (2 runs); 2 runs are done.
std::string TwoReasonStudy() {
  return "scenario = \"" + kBase +
         "\"\n"
         "set = [\"solver.max_time_s=20\", \"solver.output_interval_s=5\"]\n"
         "seed = 3\n"
         "design = \"grid\"\n"
         "outputs = [\"max_buff_force\", \"stopping_distance\"]\n"
         "[[parameter]]\n"
         "name = \"mu\"\n"
         "path = \"draft_gears.MT2.buff.mu_static\"\n"
         "distribution = \"discrete\"\n"
         "values = [0.35, 0.40, 0.45, 0.50, 0.55]\n"
         "[[parameter]]\n"
         "name = \"accel_limit\"\n"
         "path = \"solver.max_abs_acceleration_mps2\"\n"
         "distribution = \"discrete\"\n"
         "values = [0.001, 1000.0]\n"
         // tan(24 deg) = 0.445: valid with the nominal mu 0.36, invalid with mu >= 0.45
         "[[parameter]]\n"
         "name = \"angle\"\n"
         "path = \"draft_gears.MT2.buff.wedge_angle_deg\"\n"
         "distribution = \"discrete\"\n"
         "values = [24.0]\n";
}

// The report lines the two-reason sweep must print (without the "sweep: " prefix),
// built from the file: the runs of each reason in order, the first one's message.
std::string ExpectedTwoReasonReport(const SweepData& d) {
  std::vector<std::size_t> invalid, diverged;
  for (std::size_t k = 0; k < d.status.size(); ++k) {
    const double mu = d.design[k * 3], limit = d.design[k * 3 + 1], angle = d.design[k * 3 + 2];
    if (mu >= std::tan(angle * M_PI / 180.0)) {
      invalid.push_back(k);
      EXPECT_EQ(d.status[k], -1.0) << "run " << k;
      EXPECT_TRUE(Contains(d.messages[k], "mu_static")) << d.messages[k];
    } else if (limit < 1.0) {
      diverged.push_back(k);
      EXPECT_EQ(d.status[k], -1.0) << "run " << k;
      EXPECT_TRUE(Contains(d.messages[k], "diverged at t = ")) << d.messages[k];
    } else {
      EXPECT_EQ(d.status[k], 1.0) << "run " << k << ": " << d.messages[k];
    }
  }
  EXPECT_EQ(invalid.size(), 6u);
  EXPECT_EQ(diverged.size(), 2u);
  if (invalid.size() != 6 || diverged.size() != 2) return "(unexpected design)";
  std::ostringstream os;
  os << "8 of 10 runs failed:\n"
     << "  6 runs (first: " << invalid[0] << ", " << invalid[1] << ", " << invalid[2] << ", " << invalid[3] << ", "
     << invalid[4] << "): " << d.messages[invalid[0]] << "\n"
     << "  2 runs (runs " << diverged[0] << ", " << diverged[1] << "): " << d.messages[diverged[0]] << "\n";
  return os.str();
}

TEST_F(SweepTest, FailedRunsAreReportedByReasonAndExitThree) {
  const std::string study = Write("study.toml", TwoReasonStudy());
  const std::string out = P("two.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2"});
  EXPECT_EQ(r.rc, 3) << r.err;
  const SweepData d = ReadSweep(out);
  ASSERT_EQ(d.status.size(), 10u);
  const std::string report = ExpectedTwoReasonReport(d);
  EXPECT_TRUE(Contains(r.err, "sweep: " + report)) << "want:\nsweep: " << report << "got:\n" << r.err;
  // the sweep finished: no journal, statistics over the 2 done runs
  EXPECT_FALSE(fs::exists(out + ".journal"));
  {
    H5File f(out, H5File::Mode::kRead);
    EXPECT_EQ(f.ReadScalar("/statistics/max_buff_force/n"), 2.0);
  }

  // `stats` prints the same grouping (and exits 0: the statistics are fine)
  const Result st = Run({"stats", out});
  EXPECT_EQ(st.rc, 0) << st.err;
  EXPECT_TRUE(Contains(st.out, "10 runs (grid), 2 done, 8 failed\n" + report)) << st.out;

  // a resume of the finished sweep runs nothing, and reports the runs failed before
  const Result again = Run({"sweep", study, "-o", out, "--resume", "-q"});
  EXPECT_EQ(again.rc, 3) << again.err;
  EXPECT_TRUE(Contains(again.err, "sweep: " + report)) << "the report is printed even with -q: " << again.err;
}

TEST_F(SweepTest, ShardsAndMergeWithFailedRunsExitThree) {
  const std::string study = Write("study.toml", TwoReasonStudy());
  const Result one = Run({"sweep", study, "-o", P("one.h5"), "--threads", "2", "-q"});
  ASSERT_EQ(one.rc, 3) << one.err;
  // both shards hold failed runs: each part is complete, and exits 3
  for (const char* k : {"1", "2"}) {
    const Result part = Run({"sweep", study, "-o", P(std::string("p") + k + ".h5"), "--shard", std::string(k) + "/2",
                             "--threads", "1", "-q"});
    EXPECT_EQ(part.rc, 3) << part.err;
    EXPECT_TRUE(Contains(part.err, "sweep: ") && Contains(part.err, " of 5 runs failed:\n")) << part.err;
    EXPECT_FALSE(fs::exists(P(std::string("p") + k + ".h5.journal")));
  }
  // the merge writes the whole file, then exits 3 with the report of every part
  const Result m = Run({"merge", P("m.h5"), P("p1.h5"), P("p2.h5"), "-q"});
  EXPECT_EQ(m.rc, 3) << m.err;
  ASSERT_TRUE(fs::exists(P("m.h5")));
  EXPECT_FALSE(fs::exists(P("m.h5.merging")));
  const SweepData want = ReadSweep(P("one.h5")), got = ReadSweep(P("m.h5"));
  ExpectSameSweep(got, want);
  EXPECT_TRUE(Contains(m.err, "merge: " + ExpectedTwoReasonReport(got))) << m.err;
  H5File f(P("m.h5"), H5File::Mode::kRead);
  EXPECT_EQ(f.ReadScalar("/statistics/max_buff_force/n"), 2.0);
}

// ---- d. refused resumes -----------------------------------------------------------------

TEST_F(SweepTest, ResumeOfAnotherStudyOrSeedIsRefused) {
  const std::string text = Head(21) + "design = \"lhs\"\nsamples = 4\n" + kSlackParam;
  const std::string study = Write("study.toml", text);
  const std::string out = P("s.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string before = ReadText(out);

  // an existing file without --resume or --overwrite
  const Result exists = Run({"sweep", study, "-o", out});
  EXPECT_EQ(exists.rc, 2) << exists.err;
  EXPECT_TRUE(Contains(exists.err, "exists")) << exists.err;

  // another seed, by override
  const Result seed = Run({"sweep", study, "-o", out, "--resume", "--set", "seed=22"});
  EXPECT_EQ(seed.rc, 2) << seed.err;
  EXPECT_TRUE(Contains(seed.err, "different study or seed")) << seed.err;
  EXPECT_TRUE(Contains(seed.err, out)) << seed.err;

  // another seed, in another study file
  const std::string other = Write("other.toml", Head(22) + "design = \"lhs\"\nsamples = 4\n" + kSlackParam);
  const Result seed2 = Run({"sweep", other, "-o", out, "--resume"});
  EXPECT_EQ(seed2.rc, 2) << seed2.err;
  EXPECT_TRUE(Contains(seed2.err, "different study or seed")) << seed2.err;

  // the same study with a changed range
  std::string changed = text;
  changed.replace(changed.find("max = 25.0"), 10, "max = 30.0");
  const Result range = Run({"sweep", Write("study.toml", changed), "-o", out, "--resume"});
  EXPECT_EQ(range.rc, 2) << range.err;
  EXPECT_TRUE(Contains(range.err, "different study or seed")) << range.err;
  Write("study.toml", text);

  EXPECT_EQ(ReadText(out), before) << "a refused resume changed the file";

  // the same study resumes (nothing to do)
  const Result same = Run({"sweep", study, "-o", out, "--resume"});
  EXPECT_EQ(same.rc, 0) << same.err;
  EXPECT_TRUE(Contains(same.err, "4 already done, 0 to run")) << same.err;
}

TEST_F(SweepTest, ResumeWithOtherStudyOverridesIsRefused) {
  // --set changes the study as much as an edit of the file does: resuming a 4-run
  // sweep with samples = 6, or with other base-scenario overrides, must be refused too
  const std::string study = Write("study.toml", Head(21) + "design = \"lhs\"\nsamples = 4\n" + kSlackParam);
  const std::string out = P("s.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const std::string before = ReadText(out);
  const Result samples = Run({"sweep", study, "-o", out, "--resume", "--set", "samples=6"});
  EXPECT_EQ(samples.rc, 2) << samples.err;
  EXPECT_TRUE(Contains(samples.err, "different study or seed")) << samples.err;
  const Result base = Run({"sweep", study, "-o", out, "--resume", "--set",
                           "set=[\"solver.max_time_s=100\", \"solver.output_interval_s=5\"]"});
  EXPECT_EQ(base.rc, 2) << base.err;
  EXPECT_TRUE(Contains(base.err, "different study or seed")) << base.err;
  EXPECT_EQ(ReadText(out), before) << "a refused resume changed the file";
}

// ---- e. replay of one run -----------------------------------------------------------------

// Every output of run k of the sweep equals the replayed trip's value bit for bit.
void ExpectReplayMatches(const SweepData& d, const std::string& trip, std::size_t k) {
  H5File f(trip, H5File::Mode::kRead);
  ASSERT_FALSE(d.results.empty());
  for (const auto& [name, v] : d.results) {
    const std::string path = f.Exists("/summary/" + name) ? "/summary/" + name : "/energy/" + name;
    ASSERT_TRUE(f.Exists(path)) << name;
    EXPECT_TRUE(SameValues("run " + std::to_string(k) + " " + name, {f.ReadScalar(path)}, {v[k]}));
  }
}

TEST_F(SweepTest, RunFromSweepReplaysARunExactly) {
  const std::string study = Write("study.toml", Head(31) + "design = \"lhs\"\nsamples = 4\n" + kSlackParam +
                                                    kPreloadPerConnection + kLayoutParam);
  const std::string out = P("r.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const SweepData d = ReadSweep(out);
  for (double s : d.status) ASSERT_EQ(s, 1.0);
  for (std::size_t k : {0u, 3u}) {
    const std::string trip = P("trip" + std::to_string(k) + ".h5");
    const Result t = Run({"run", "--from-sweep", out, "--run", std::to_string(k), "-o", trip, "-q"});
    ASSERT_EQ(t.rc, 0) << t.err;
    ExpectReplayMatches(d, trip, k);
  }
  const Result bad = Run({"run", "--from-sweep", out, "--run", "4", "-o", P("bad.h5"), "-q"});
  EXPECT_EQ(bad.rc, 2) << bad.err;
  EXPECT_TRUE(Contains(bad.err, "runs 0 to 3")) << bad.err;
  EXPECT_FALSE(fs::exists(P("bad.h5")));
}

TEST_F(SweepTest, RunFromSweepReplaysARunOfASweepWithOverrides) {
  // the sweep ran with --set seed=32 (and samples=3): the replay must use them too
  const std::string study = Write("study.toml", Head(31) + "design = \"lhs\"\nsamples = 4\n" + kSlackParam + kDelayParam);
  const std::string out = P("r.h5");
  const Result r = Run({"sweep", study, "-o", out, "--threads", "2", "--set", "seed=32", "--set", "samples=3"});
  ASSERT_EQ(r.rc, 0) << r.err;
  const SweepData d = ReadSweep(out);
  ASSERT_EQ(d.status.size(), 3u);
  const std::string trip = P("trip.h5");
  const Result t = Run({"run", "--from-sweep", out, "--run", "2", "-o", trip, "-q"});
  ASSERT_EQ(t.rc, 0) << t.err;
  ExpectReplayMatches(d, trip, 2);
  const Result bad = Run({"run", "--from-sweep", out, "--run", "3", "-o", P("bad.h5"), "-q"});
  EXPECT_EQ(bad.rc, 2) << "the sweep has 3 runs; " << bad.err;
}

// ---- f. study-file errors ----------------------------------------------------------------

struct BadStudy {
  const char* name;
  std::string text;
  std::vector<std::string> must_say;
  std::vector<std::string> extra_args = {};
};

TEST_F(SweepTest, StudyFileErrorsExitTwoWithAClearMessage) {
  const std::string slack = kSlackParam;
  const std::vector<BadStudy> cases = {
      {"unknown parameter path",
       Head() + "[[parameter]]\npath = \"draft_gears.MT2.slck_mm\"\nmin = 5.0\nmax = 25.0\n",
       {"draft_gears.MT2.slck_mm", "parameter[1]"}},
      {"min above max",
       Head() + "[[parameter]]\npath = \"draft_gears.MT2.slack_mm\"\nmin = 25.0\nmax = 5.0\n",
       {"min = 25", "max = 5", "parameter[1]", "study.toml:"}},
      {"layout syntax error",
       Head() + "[[parameter]]\npath = \"consist.layout\"\nvalues = [\"2L+54W+2L+54W\", \"2L++54W\"]\n",
       {"invalid layout", "2L++54W", "values"}},
      {"saltelli with 10 samples",
       Head() + "design = \"saltelli\"\nsamples = 10\n" + slack,
       {"power of two", "8 or 16", "samples"}},
      {"unknown study key", Head() + "sampels = 10\n" + slack, {"unknown key", "sampels", "samples"}},
      {"unknown parameter key",
       Head() + "[[parameter]]\npath = \"draft_gears.MT2.slack_mm\"\ndistrbution = \"normal\"\nmin = 5.0\nmax = 25.0\n",
       {"unknown key", "distrbution"}},
      {"unknown distribution",
       Head() + "[[parameter]]\npath = \"draft_gears.MT2.slack_mm\"\ndistribution = \"gaussian\"\nmean = 5.0\nstd = 1.0\n",
       {"gaussian", "truncated_normal"}},
      {"misspelt distribution key, with the keys of a normal",
       Head() + "[[parameter]]\npath = \"draft_gears.MT2.slack_mm\"\ndistrbution = \"normal\"\nmean = 5.0\nstd = 1.0\n",
       {"distrbution"}},
      {"unknown design", Head() + "design = \"halton\"\n" + slack, {"halton", "saltelli"}},
      {"unknown output", Head() + "outputs = [\"max_buf_force\"]\n" + slack, {"max_buf_force", "max_buff_force"}},
      {"bad limit", Head() + "limits = [\"max_buff_force < 2250 kN\"]\n" + slack, {"max_buff_force < 2250 kN", "<="}},
      {"no parameter", Head(), {"[[parameter]]"}},
      {"missing scenario file",
       "scenario = \"no_such_scenario.toml\"\n" + slack,
       {"no_such_scenario.toml", "not found"}},
      {"unknown key by --set", Head() + slack, {"--set", "sampels"}, {"--set", "sampels=3"}},
      {"per connection on a non-gear path",
       Head() + "[[parameter]]\npath = \"air_brake.dp_delay_s\"\nper = \"connection\"\nmin = 0.0\nmax = 1.0\n",
       {"per = \"connection\"", "draft_gears"}},
      {"discrete weights of the wrong length",
       Head() + "[[parameter]]\npath = \"air_brake.dp_delay_s\"\ndistribution = \"discrete\"\nvalues = [0.0, 1.0]\n"
                "weights = [1.0]\n",
       {"weights", "one weight per value"}},
  };
  for (const BadStudy& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string study = Write("study.toml", c.text);
    const std::string out = P("bad.h5");
    std::vector<std::string> args = {"sweep", study, "-o", out, "--threads", "1"};
    args.insert(args.end(), c.extra_args.begin(), c.extra_args.end());
    const Result r = Run(args);
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_TRUE(Contains(r.err, "error: ")) << r.err;
    for (const std::string& s : c.must_say) EXPECT_TRUE(Contains(r.err, s)) << "missing \"" << s << "\" in: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << "bad input left " << out;
    EXPECT_FALSE(fs::exists(out + ".journal"));
    EXPECT_FALSE(fs::exists(out + ".partial"));
    fs::remove(out);
    fs::remove(out + ".journal");
  }
}

TEST_F(SweepTest, LayoutWithAnUnknownVehicleTypeIsAStudyError) {
  // "54X" is well-formed but the base scenario has no vehicle type X: every run with
  // that layout would fail, so the study reader must say so up front (as it does for
  // parameter paths) instead of running the sweep.
  const std::string study =
      Write("study.toml", Head() + "samples = 4\n[[parameter]]\npath = \"consist.layout\"\n"
                                   "values = [\"2L+54W+2L+54W\", \"2L+54X+2L\"]\n");
  const Result r = Run({"sweep", study, "-o", P("bad.h5"), "--threads", "1"});
  EXPECT_EQ(r.rc, 2) << r.err;
  EXPECT_TRUE(Contains(r.err, "2L+54X+2L")) << r.err;
  EXPECT_TRUE(Contains(r.err, "unknown vehicle type")) << r.err;
  EXPECT_FALSE(fs::exists(P("bad.h5")));
}

TEST_F(SweepTest, BadStudyLeavesAnExistingFileUntouched) {
  const std::string out = Write("old.h5", "not a sweep file, but must survive\n");
  const std::string study = Write("study.toml", Head() + "design = \"saltelli\"\nsamples = 10\n" + kSlackParam);
  for (const char* flag : {"--overwrite", "--resume"}) {
    const Result r = Run({"sweep", study, "-o", out, flag});
    EXPECT_EQ(r.rc, 2) << r.err;
    EXPECT_EQ(ReadText(out), "not a sweep file, but must survive\n") << flag;
  }
}

}  // namespace
