// The sweep runner: OpenMP over runs, a journal of finished runs, one HDF5 writer.
#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "io/input_error.h"
#include "io/hdf5_file.h"
#include "io/outputs.h"
#include "io/trip_file.h"
#include "sweep/failures.h"
#include "sweep/statistics.h"
#include "sweep/sweep.h"

namespace haulsim::sweep {
namespace fs = std::filesystem;
namespace {

std::atomic<bool> g_interrupted{false};
constexpr std::size_t kMessageWidth = 512;  // bytes of /runs/message per run (longer ones are cut)
extern "C" void OnSigint(int) { g_interrupted = true; }


// --- journal: one line per finished run -------------------------------------------
//   R <run> <status> <n> <hexfloat outputs...> <hex message> <checksum>
// A torn last line (no newline, bad checksum) is ignored.
std::uint64_t Checksum(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

std::string Hex(const std::string& s) {
  static const char* d = "0123456789abcdef";
  std::string out;
  for (unsigned char c : s) {
    out += d[c >> 4];
    out += d[c & 15];
  }
  return out.empty() ? "-" : out;
}

std::string Unhex(const std::string& s) {
  if (s == "-") return {};
  std::string out;
  for (std::size_t i = 0; i + 1 < s.size(); i += 2) out += static_cast<char>(std::stoi(s.substr(i, 2), nullptr, 16));
  return out;
}

std::string JournalLine(const RunResult& r) {
  std::ostringstream os;
  os << "R " << r.run << " " << r.status << " " << r.outputs.size();
  char buf[64];
  for (double v : r.outputs) {
    std::snprintf(buf, sizeof buf, " %a", v);
    os << buf;
  }
  os << " " << Hex(r.message);
  const std::string body = os.str();
  return body + " " + std::to_string(Checksum(body)) + "\n";
}

bool ParseJournalLine(const std::string& line, RunResult& r) {
  const auto sp = line.rfind(' ');
  if (sp == std::string::npos) return false;
  const std::string body = line.substr(0, sp);
  if (std::to_string(Checksum(body)) != line.substr(sp + 1)) return false;
  std::istringstream is(body);
  std::string tag, msg;
  std::size_t n = 0;
  if (!(is >> tag >> r.run >> r.status >> n) || tag != "R") return false;
  r.outputs.resize(n);
  for (double& v : r.outputs) {
    std::string t;
    if (!(is >> t)) return false;
    v = std::strtod(t.c_str(), nullptr);
  }
  if (!(is >> msg)) return false;
  r.message = Unhex(msg);
  return true;
}

// Reads the journal; returns false if its header names another study.
bool ReadJournal(const std::string& path, const std::string& hash, std::vector<RunResult>& out, std::string* header) {
  std::ifstream in(path);
  if (!in) return true;
  std::string line;
  if (!std::getline(in, line)) return true;
  if (header) *header = line;
  if (line != "haulsim-journal 1 " + hash) return false;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline: a torn last record
    RunResult r;
    if (ParseJournalLine(line, r)) out.push_back(r);
  }
  return true;
}

// --- the sweep file ------------------------------------------------------------------
void WriteSkeleton(const RunPlan& plan, const std::string& path, const std::string& shard = "1/1") {
  const std::string partial = path + ".partial";
  {
    io::H5File f(partial, io::H5File::Mode::kCreate);
    const std::size_t N = plan.rows, P = plan.P();
    f.SetAttr("/", "haulsim_version", HAULSIM_VERSION);
    f.SetAttr("/", "created_utc", io::UtcNowIso());
    f.SetAttr("/", "study_toml", plan.study.text);
    f.SetAttr("/", "study_path", fs::absolute(plan.study.path).string());
    f.SetAttr("/", "study_resolved_toml", plan.study.resolved_toml);
    f.SetAttr("/", "scenario_resolved_toml", plan.base_resolved);
    f.SetAttr("/", "seed", std::to_string(plan.study.seed));
    f.SetAttr("/", "study_hash", plan.hash);
    f.SetAttr("/", "shard", shard);
    f.SetAttrStrings("/", "study_overrides", plan.study.overrides);
    f.WriteMatrix("/design/values", N, P, plan.values, "mixed (see attribute units)");
    f.SetAttrStrings("/design/values", "names", plan.names);
    f.SetAttrStrings("/design/values", "units", plan.units);
    f.SetAttr("/design", "method", DesignMethodName(plan.spec.method));
    if (plan.spec.method == DesignMethod::kSaltelli) f.SetAttr("/design", "base_samples", plan.spec.samples);
    if (plan.spec.method == DesignMethod::kMorris) {
      f.SetAttr("/design", "trajectories", plan.spec.samples);
      f.SetAttr("/design", "levels", plan.spec.morris_levels);
    }
    if (plan.layout_param >= 0) {
      std::vector<std::string> lay(N);
      const auto& names = plan.study.parameters[plan.layout_param].layouts;
      for (std::size_t r = 0; r < N; ++r) lay[r] = names[static_cast<std::size_t>(plan.values[r * P + plan.layout_param])];
      f.WriteStrings("/design/layout", lay, "1");
      // which column is the category, and its values in the study's order (for stats)
      f.SetAttrStrings("/design/layout", "parameter", {plan.names[static_cast<std::size_t>(plan.layout_param)]});
      f.SetAttrStrings("/design/layout", "values", names);
    }
    f.WriteVectorInt("/runs/status", std::vector<std::int64_t>(N, 0), "1");
    f.SetAttr("/runs/status", "meaning", "0 pending, 1 done, -1 failed");
    // fixed width: no string heap, so a kill mid-write cannot damage committed messages
    f.CreateFixedStrings("/runs/message", N, kMessageWidth, "1");
    for (const std::string& o : plan.study.outputs) {
      const io::OutputSpec* spec = io::FindSweepOutput(o);  // the study reader checked the names
      if (!spec) throw io::InputError("\"" + o + "\" is not a sweep output (allowed: " + io::SweepOutputNames() + ")");
      f.WriteVector("/results/" + o, std::vector<double>(N, NAN), spec->units);
    }
    std::vector<std::string> lim;
    for (const io::LimitSpec& l : plan.study.limits) lim.push_back(l.text);
    f.SetAttrStrings("/results", "limits", lim);
  }
  fs::rename(partial, path);
}

void WriteResult(io::H5File& f, const RunPlan& plan, const RunResult& r) {
  for (std::size_t o = 0; o < plan.study.outputs.size(); ++o)
    f.WriteElement("/results/" + plan.study.outputs[o], r.run, r.outputs[o]);
  if (!r.message.empty()) f.WriteElementFixedString("/runs/message", r.run, r.message);
  f.WriteElementInt("/runs/status", r.run, r.status);  // the commit marker, last
}

bool FileMatches(const std::string& path, const std::string& hash, std::string* found, bool* readable) {
  try {
    io::H5File f(path, io::H5File::Mode::kRead);
    *readable = f.Exists("/runs/status") && f.Exists("/design/values");
    *found = f.ReadAttrString("/", "study_hash");
    return *found == hash;
  } catch (const std::exception&) {
    *readable = false;
    return false;
  }
}

void Progress(std::size_t done, std::size_t failed, std::size_t total, double elapsed, bool tty, bool final) {
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double eta = rate > 0 ? static_cast<double>(total - std::min(total, done)) / rate : 0.0;
  if (tty) {
    const int width = 28;
    const int fill = total ? static_cast<int>(static_cast<double>(width) * static_cast<double>(done) / static_cast<double>(total)) : width;
    std::fprintf(stderr, "\r  [%-*.*s] %zu/%zu  failed %zu  %.2f runs/s  ETA %.0f s   ", width, fill,
                 "############################", done, total, failed, rate, eta);
    if (final) std::fprintf(stderr, "\n");
  } else {
    std::fprintf(stderr, "sweep: %zu/%zu runs done, %zu failed, %.2f runs/s, ETA %.0f s\n", done, total, failed, rate, eta);
  }
  std::fflush(stderr);
}

// Kept histories: the first k runs and the k worst by an output, replayed after the
// sweep (runs are deterministic) into /histories/run_<id>/ with the trip-file layout.
void WriteHistories(const RunPlan& plan, const std::string& out, bool quiet) {
  const io::StudySpec& st = plan.study;
  if (st.keep_first <= 0 && st.keep_worst <= 0 && !st.keep_all) return;
  io::H5File f(out, io::H5File::Mode::kReadWrite);
  const std::vector<double> status = f.ReadVector("/runs/status");
  std::set<std::size_t> keep;
  for (std::size_t i = 0; i < status.size() && keep.size() < static_cast<std::size_t>(st.keep_first); ++i)
    if (status[i] > 0) keep.insert(i);
  if (st.keep_all)
    for (std::size_t i = 0; i < status.size(); ++i)
      if (status[i] > 0) keep.insert(i);
  if (st.keep_worst > 0 && f.Exists("/results/" + st.worst_by)) {
    const std::vector<double> v = f.ReadVector("/results/" + st.worst_by);
    std::vector<std::size_t> idx;
    for (std::size_t i = 0; i < v.size(); ++i)
      if (status[i] > 0 && std::isfinite(v[i])) idx.push_back(i);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return v[a] > v[b] || (v[a] == v[b] && a < b); });
    for (std::size_t k = 0; k < idx.size() && k < static_cast<std::size_t>(st.keep_worst); ++k) keep.insert(idx[k]);
  }
  for (std::size_t run : keep) {
    const std::string group = "/histories/run_" + std::to_string(run);
    if (f.Exists(group + "/history/time")) continue;
    TrainModel m = BuildRunModel(plan, run);
    m.solver.output_interval_s = std::max(st.history_interval_s, m.solver.step_s);
    io::TripFileWriter w(f, group, m, io::TripFileInputs{st.text, plan.base_resolved, st.path});
    const TripResult r = RunTrip(m, &w);
    w.Commit(m, r);
    f.SetAttr(group, "run", static_cast<double>(run));
    if (!quiet) std::cerr << "sweep: kept the history of run " << run << " in " << group << "\n";
  }
  f.Flush();
}

}  // namespace

int RunSweep(const RunPlan& plan, const SweepOptions& o, SweepOutcome* outcome) {
  const std::string& out = o.output;
  const std::string journal = out + ".journal";
  const std::string shard_text = std::to_string(o.shard) + "/" + std::to_string(o.shards);
  const std::size_t N = plan.rows;
  std::vector<char> complete(N, 0);
  std::size_t n_failed = 0;
  std::vector<RunResult> journaled;

  if ((fs::exists(out) || fs::exists(journal)) && !o.resume && !o.overwrite) {
    std::cerr << "error: " << (fs::exists(out) ? out : journal)
              << " exists; use --resume to continue that sweep or --overwrite to replace it\n";
    return 2;
  }
  if (o.resume) {
    if (!fs::exists(out) && !fs::exists(journal)) {
      std::cerr << "error: --resume: " << out << " does not exist; nothing to resume\n";
      return 2;
    }
    std::string found, header;
    bool readable = false;
    const bool match = fs::exists(out) && FileMatches(out, plan.hash, &found, &readable);
    if (!ReadJournal(journal, plan.hash, journaled, &header)) {
      std::cerr << "error: --resume: " << journal << " belongs to a different study or seed (" << header
                << ", this study is " << plan.hash << "); refusing to mix them\n";
      return 2;
    }
    if (fs::exists(out) && readable && match) {
      io::H5File f(out, io::H5File::Mode::kRead);
      const std::string was = f.ReadAttrString("/", "shard");
      if (was != shard_text) {
        std::cerr << "error: --resume: " << out << " holds shard " << was << ", not " << shard_text << "\n";
        return 2;
      }
    }
    if (fs::exists(out) && readable && !match) {
      std::cerr << "error: --resume: " << out << " was written by a different study or seed (study hash " << found
                << ", this study and seed give " << plan.hash << "); refusing to resume it\n";
      return 2;
    }
    if (!readable || fs::exists(journal)) {
      // a kill may have caught the writer mid-fold, leaving the file unreadable or with
      // half-written strings: the journal holds every finished run, so the file is
      // rebuilt from the design and the journal
      std::cerr << "sweep: rebuilding " << out << " from the design and the " << journaled.size()
                << " finished run(s) in " << journal << (fs::exists(out) && !readable ? " (the file was unreadable)" : "")
                << "\n";
      WriteSkeleton(plan, out, shard_text);
    } else {
      io::H5File f(out, io::H5File::Mode::kRead);
      const std::vector<double> st = f.ReadVector("/runs/status");
      for (std::size_t i = 0; i < N && i < st.size(); ++i) {
        complete[i] = st[i] != 0.0;
        n_failed += st[i] < 0.0;
      }
    }
  } else {
    if (fs::exists(out)) fs::remove(out);
    fs::remove(journal);
    try {
      WriteSkeleton(plan, out, shard_text);
    } catch (const io::Hdf5Error& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 4;
    }
  }

  // the journal: fold earlier records into the file, then append new ones
  std::FILE* jf = nullptr;
  {
    const bool fresh = !fs::exists(journal);
    jf = std::fopen(journal.c_str(), "a");
    if (!jf) {
      std::cerr << "error: cannot open " << journal << " for writing\n";
      return 4;
    }
    if (fresh) std::fprintf(jf, "haulsim-journal 1 %s\n", plan.hash.c_str());
    std::fflush(jf);
  }
  try {
    io::H5File f(out, io::H5File::Mode::kReadWrite);
    for (const RunResult& r : journaled) {
      if (r.run >= N || complete[r.run]) continue;
      WriteResult(f, plan, r);
      complete[r.run] = 1;
      n_failed += r.status < 0;
    }
    f.Flush();
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    std::fclose(jf);
    return 4;
  }

  // this shard's runs (all of them without --shard)
  const auto in_shard = [&](std::size_t i) {
    return static_cast<int>(i % static_cast<std::size_t>(o.shards)) == o.shard - 1;
  };
  std::size_t shard_total = 0;
  std::vector<std::size_t> pending;
  for (std::size_t i = 0; i < N; ++i) {
    if (!in_shard(i)) continue;
    ++shard_total;
    if (!complete[i]) pending.push_back(i);
  }
  const std::size_t already = shard_total - pending.size();
  const std::size_t total = shard_total;
  const int threads = o.threads > 0 ? o.threads : omp_get_max_threads();
  if (!o.quiet)
    std::cerr << "sweep: " << total << " runs (" << DesignMethodName(plan.spec.method) << ", seed " << plan.study.seed
              << (o.shards > 1 ? ", shard " + std::to_string(o.shard) + "/" + std::to_string(o.shards) + " of " +
                                     std::to_string(N) + " runs"
                               : std::string())
              << "), " << already << " already done, " << pending.size() << " to run on " << threads << " thread(s)\n";

  // one writer thread owns the HDF5 file; workers hand it results
  std::mutex mu;
  std::condition_variable cv;
  std::deque<RunResult> queue;
  bool finished = false;
  std::atomic<bool> stop{false};
  std::atomic<std::size_t> done_count{already}, failed_count{n_failed};
  std::string writer_error;
  const auto t0 = std::chrono::steady_clock::now();
  const bool tty = isatty(STDERR_FILENO);
  std::thread writer([&] {
    try {
      io::H5File f(out, io::H5File::Mode::kReadWrite);
      auto last_log = std::chrono::steady_clock::now();
      for (;;) {
        std::deque<RunResult> batch;
        bool fin;
        {
          std::unique_lock<std::mutex> lk(mu);
          cv.wait_for(lk, std::chrono::seconds(2), [&] { return finished || queue.size() >= 32; });
          batch.swap(queue);
          fin = finished;
        }
        for (const RunResult& r : batch) WriteResult(f, plan, r);
        if (!batch.empty()) f.Flush();
        const auto now = std::chrono::steady_clock::now();
        const double el = std::chrono::duration<double>(now - t0).count();
        if (!o.quiet && (tty ? now - last_log > std::chrono::milliseconds(500) : now - last_log > std::chrono::seconds(5))) {
          Progress(done_count - already, failed_count, total - already, el, tty, false);
          last_log = now;
        }
        if (fin) {
          std::lock_guard<std::mutex> lk(mu);
          if (queue.empty()) break;
        }
      }
    } catch (const std::exception& e) {
      writer_error = e.what();
      stop = true;
    }
  });

  g_interrupted = false;
  auto old_handler = std::signal(SIGINT, OnSigint);
  bool aborted = false;
  std::string abort_msg;
  const long n_pending = static_cast<long>(pending.size());
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long i = 0; i < n_pending; ++i) {
    if (stop || g_interrupted) continue;
    RunResult r = ExecuteRun(plan, pending[static_cast<std::size_t>(i)]);
    {
      std::lock_guard<std::mutex> lk(mu);
      const std::string line = JournalLine(r);
      std::fwrite(line.data(), 1, line.size(), jf);
      std::fflush(jf);
      fdatasync(fileno(jf));
      ++done_count;
      if (r.status < 0) {
        ++failed_count;
        if (plan.study.on_failure == "abort" && !aborted) {
          aborted = true;
          abort_msg = "run " + std::to_string(r.run) + ": " + r.message;
          stop = true;
        }
      }
      queue.push_back(std::move(r));
    }
    cv.notify_one();
  }
  std::signal(SIGINT, old_handler);
  {
    std::lock_guard<std::mutex> lk(mu);
    finished = true;
  }
  cv.notify_one();
  writer.join();
  std::fclose(jf);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.quiet) Progress(done_count - already, failed_count, total - already, elapsed, tty, true);
  if (!writer_error.empty()) {
    std::cerr << "error: writing " << out << ": " << writer_error << " (the journal " << journal
              << " keeps every finished run; rerun with --resume)\n";
    return 4;
  }
  const std::size_t ran = done_count - already;
  if (!o.quiet)
    std::cerr << "sweep: " << ran << " run(s) in " << elapsed << " s (" << (elapsed > 0 ? static_cast<double>(ran) / elapsed : 0.0)
              << " runs/s), " << failed_count << " failed of " << done_count << " done\n";
  // the failed runs in the file by reason (those of earlier invocations too); printed
  // even with -q, since they explain exit code 3
  RunTally tally;
  try {
    tally = TallyRunsOfFile(out);
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: reading the run statuses of " << out << ": " << e.what() << "\n";
    return 4;
  }
  const auto report = [&] {
    if (o.report_failures) std::cerr << FailureReport(tally, total, "sweep: ");
  };
  if (outcome) {
    outcome->complete = done_count == total;
    outcome->failed = tally.failed;
  }
  if (g_interrupted) {
    report();
    std::cerr << "sweep: interrupted; " << done_count << " of " << total << " runs are in " << out
              << "; continue with --resume\n";
    return 130;
  }
  if (aborted) {
    report();
    std::cerr << "error: on_failure = \"abort\": " << abort_msg << "\n";
    return 3;
  }
  if (done_count == total) {
    if (o.shards > 1) {  // a shard: histories and statistics come with the merge
      fs::remove(journal);
      if (!o.quiet) std::cerr << "sweep: shard " << o.shard << "/" << o.shards << " complete; join the parts with `haulsim merge`\n";
      report();
      return tally.failed ? 3 : 0;
    }
    try {
      WriteHistories(plan, out, o.quiet);
    } catch (const std::exception& e) {
      std::cerr << "error: writing kept histories to " << out << ": " << e.what() << "\n";
      return 4;
    }
    fs::remove(journal);  // everything is in the HDF5 file
    try {
      ComputeStatistics(out, "", false);
    } catch (const std::exception& e) {
      std::cerr << "error: statistics of " << out << ": " << e.what() << "\n";
      return 4;
    }
    if (!o.quiet) std::cerr << "sweep: statistics written; print them with `haulsim stats " << out << "`\n";
  }
  report();
  return tally.failed ? 3 : 0;
}

}  // namespace haulsim::sweep

namespace haulsim::sweep {

int MergeSweeps(const std::string& output, const std::vector<std::string>& parts, bool allow_missing, bool quiet) {
  if (parts.empty()) {
    std::cerr << "error: merge: no part files given\n";
    return 2;
  }
  if (fs::exists(output)) {
    std::cerr << "error: merge: " << output << " exists; remove it first (nothing is overwritten)\n";
    return 2;
  }
  RunPlan plan;
  std::string hash;
  try {
    io::H5File first(parts[0], io::H5File::Mode::kRead);
    hash = first.ReadAttrString("/", "study_hash");
    plan = PlanFromSweepFile(parts[0]);
  } catch (const std::exception& e) {
    std::cerr << "error: merge: " << parts[0] << ": " << e.what() << "\n";
    return 2;
  }
  plan.hash = hash;
  const std::size_t N = plan.rows;
  const std::string tmp = output + ".merging";
  std::vector<int> owner(N, -1);
  try {
    WriteSkeleton(plan, tmp, "merged");
    io::H5File out(tmp, io::H5File::Mode::kReadWrite);
    for (std::size_t p = 0; p < parts.size(); ++p) {
      io::H5File f(parts[p], io::H5File::Mode::kRead);
      const std::string h = f.ReadAttrString("/", "study_hash");
      if (h != hash)
        throw io::InputError(parts[p] + " is from another study or seed (study hash " + h + ", " + parts[0] +
                             " has " + hash + "); parts must come from the same study text, --set and seed");
      const std::vector<double> status = f.ReadVector("/runs/status");
      if (status.size() != N) throw io::InputError(parts[p] + " has " + std::to_string(status.size()) + " runs, not " + std::to_string(N));
      std::vector<std::uint64_t> failed;  // only failed runs carry a message
      for (std::size_t i = 0; i < N; ++i)
        if (status[i] < 0) failed.push_back(i);
      const std::vector<std::string> msg = f.ReadStringsAt("/runs/message", failed);
      std::vector<std::vector<double>> res;
      for (const std::string& o : plan.study.outputs) res.push_back(f.ReadVector("/results/" + o));
      for (std::size_t i = 0; i < N; ++i) {
        if (status[i] == 0.0) continue;
        if (owner[i] >= 0)
          throw io::InputError("run " + std::to_string(i) + " is done in both " + parts[static_cast<std::size_t>(owner[i])] +
                               " and " + parts[p] + " (overlapping parts)");
        owner[i] = static_cast<int>(p);
        RunResult r;
        r.run = i;
        r.status = static_cast<int>(status[i]);
        r.message = msg[i];
        for (const auto& v : res) r.outputs.push_back(v[i]);
        WriteResult(out, plan, r);
      }
    }
    std::vector<std::size_t> missing;
    for (std::size_t i = 0; i < N; ++i)
      if (owner[i] < 0) missing.push_back(i);
    if (!missing.empty()) {
      std::ostringstream os;
      os << missing.size() << " of " << N << " runs are in no part (first:";
      for (std::size_t k = 0; k < missing.size() && k < 10; ++k) os << " " << missing[k];
      os << "); a shard is missing or incomplete";
      if (!allow_missing) throw io::InputError(os.str() + " (merge anyway with --allow-missing)");
      std::cerr << "merge: warning: " << os.str() << "; merged anyway (--allow-missing)\n";
    }
    out.Flush();
  } catch (const std::exception& e) {
    fs::remove(tmp);
    std::cerr << "error: merge: " << e.what() << "\n";
    return 2;
  }
  try {
    if (!allow_missing) WriteHistories(plan, tmp, quiet);
    ComputeStatistics(tmp, "", false);
    fs::rename(tmp, output);
  } catch (const std::exception& e) {
    fs::remove(tmp);
    std::cerr << "error: merge: " << e.what() << "\n";
    return 4;
  }
  if (!quiet) std::cerr << "merge: wrote " << output << " from " << parts.size() << " part(s)\n";
  // the merged file is complete and valid; failed runs in it make the exit code 3
  RunTally tally;
  try {
    tally = TallyRunsOfFile(output);
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: merge: reading the run statuses of " << output << ": " << e.what() << "\n";
    return 4;
  }
  std::cerr << FailureReport(tally, N, "merge: ");
  return tally.failed ? 3 : 0;
}

}  // namespace haulsim::sweep
