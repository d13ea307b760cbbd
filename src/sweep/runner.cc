// The sweep runner: OpenMP over runs, a journal of finished runs, one HDF5 writer.
#include <fcntl.h>
#include <omp.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <cstring>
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

std::atomic<int> g_interrupted{0};  // the signal that stops the sweep, 0 if none
constexpr std::size_t kMessageWidth = 512;  // bytes of /runs/message per run (longer ones are cut)
extern "C" void OnStopSignal(int sig) { g_interrupted = sig; }
constexpr int kMaxThreads = 1024;  // --threads above this is refused


// --- journal: one line per finished run -------------------------------------------
//   R <run> <status> <n> <hexfloat outputs...> <hex message> <checksum>
// Every field is checked before a record is used; a record that fails any check (a
// torn or damaged line, a run outside the design, a wrong output count, a status other
// than 1 or -1, a message that is not hex) is ignored and counted.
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

int HexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

// false if `s` is not "-" or an even number of hex digits
bool Unhex(const std::string& s, std::string& out) {
  out.clear();
  if (s == "-") return true;
  if (s.empty() || s.size() % 2 != 0 || s.size() > 2 * 65536) return false;
  for (std::size_t i = 0; i < s.size(); i += 2) {
    const int hi = HexDigit(s[i]), lo = HexDigit(s[i + 1]);
    if (hi < 0 || lo < 0) return false;
    out += static_cast<char>(hi * 16 + lo);
  }
  return true;
}

std::string JournalHeader(const std::string& hash) { return "haulsim-journal 1 " + hash; }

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

bool ParseCount(const std::string& t, std::size_t& v) {
  if (t.empty() || t.size() > 19) return false;
  const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
  return ec == std::errc() && p == t.data() + t.size();
}

// A record of a plan with `runs` runs and `outputs` outputs, every field checked.
bool ParseJournalLine(const std::string& line, std::size_t runs, std::size_t outputs, RunResult& r) {
  const auto sp = line.rfind(' ');
  if (sp == std::string::npos) return false;
  const std::string body = line.substr(0, sp);
  if (std::to_string(Checksum(body)) != line.substr(sp + 1)) return false;
  std::vector<std::string> tok;
  std::istringstream is(body);
  for (std::string t; is >> t;) {
    tok.push_back(t);
    if (tok.size() > outputs + 5) return false;  // more fields than a record of this plan has
  }
  std::size_t n = 0;
  if (tok.size() != outputs + 5 || tok[0] != "R" || !ParseCount(tok[1], r.run) || r.run >= runs ||
      !ParseCount(tok[3], n) || n != outputs)
    return false;
  if (tok[2] == "1")
    r.status = 1;
  else if (tok[2] == "-1")
    r.status = -1;
  else
    return false;
  r.outputs.assign(n, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::string& t = tok[4 + i];
    char* end = nullptr;
    r.outputs[i] = std::strtod(t.c_str(), &end);
    if (end == t.c_str() || *end != '\0') return false;
  }
  return Unhex(tok[4 + n], r.message);
}

// What --resume found in a journal.
struct JournalScan {
  enum class Header { kNone, kEmpty, kOurs, kForeign, kDamaged } header = Header::kNone;
  std::string first_line;          // the header line as found
  std::vector<RunResult> records;  // the valid records
  std::size_t ignored = 0;         // complete lines that are not valid records
  bool torn = false;               // the last line has no newline (a torn record)
};

bool LooksLikeHeader(const std::string& line) {
  static const std::string pre = "haulsim-journal 1 ";
  if (line.size() != pre.size() + 16 || line.compare(0, pre.size(), pre) != 0) return false;
  for (std::size_t i = pre.size(); i < line.size(); ++i)
    if (HexDigit(line[i]) < 0 || std::isupper(static_cast<unsigned char>(line[i]))) return false;
  return true;
}

JournalScan ScanJournal(const std::string& path, const RunPlan& plan) {
  JournalScan s;
  std::ifstream in(path, std::ios::binary);
  if (!in) return s;
  const std::string expected = JournalHeader(plan.hash);
  bool first = true;
  std::string line;
  while (std::getline(in, line)) {
    const bool complete = !in.eof();  // getline stopped at a newline, not at the end
    if (first) {
      first = false;
      s.first_line = line;
      if (line == expected && complete)
        s.header = JournalScan::Header::kOurs;
      else if (!complete && expected.compare(0, line.size(), line) == 0)
        s.header = JournalScan::Header::kEmpty;  // a kill while the header was written
      else if (LooksLikeHeader(line))
        s.header = JournalScan::Header::kForeign;
      else
        s.header = JournalScan::Header::kDamaged;
      RunResult r;  // a lost header: the first line may be a record
      if (s.header == JournalScan::Header::kDamaged && complete &&
          ParseJournalLine(line, plan.rows, plan.study.outputs.size(), r))
        s.records.push_back(std::move(r));
      continue;
    }
    if (!complete) {
      s.torn = true;
      break;
    }
    RunResult r;
    if (ParseJournalLine(line, plan.rows, plan.study.outputs.size(), r))
      s.records.push_back(std::move(r));
    else
      ++s.ignored;
  }
  if (first) s.header = JournalScan::Header::kEmpty;  // an empty file
  return s;
}

// --- the lock file: one writer per sweep file ------------------------------------------
// OUT.h5.lock, held with flock(2) for the whole sweep; it names the running process.
// The holder removes it at the end. A process that opened the file just before it was
// removed finds, after taking the lock, that the path names another file, and retries.
class SweepLock {
 public:
  SweepLock() = default;
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;
  ~SweepLock() { Release(); }

  // "" once the lock is held; otherwise why not (`refused`: another process holds it)
  std::string Acquire(const std::string& path, const std::string& out, bool* refused) {
    *refused = false;
    for (int attempt = 0; attempt < 10; ++attempt) {
      const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
      if (fd < 0)
        return "cannot create the lock file " + path + ": " + std::strerror(errno) +
               " (a sweep writes OUT.h5, OUT.h5.journal and OUT.h5.lock in the directory of OUT.h5)";
      if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
        const int e = errno;
        std::string holder;
        if (e == EWOULDBLOCK) {
          char buf[512];
          const ssize_t n = pread(fd, buf, sizeof buf - 1, 0);
          if (n > 0) holder.assign(buf, static_cast<std::size_t>(n));
          while (!holder.empty() && (holder.back() == '\n' || holder.back() == '\r')) holder.pop_back();
        }
        close(fd);
        if (e == ENOLCK || e == EOPNOTSUPP || e == ENOSYS || e == EINVAL) {
          // a file system without flock (some network file systems): go on unlocked
          std::cerr << "sweep: warning: cannot lock " << path << " (" << std::strerror(e)
                    << "); a second sweep writing " << out << " would not be detected\n";
          std::remove(path.c_str());
          return "";
        }
        if (e != EWOULDBLOCK) return "cannot lock " + path + ": " + std::strerror(e);
        *refused = true;
        return out + " is being written by another haulsim sweep (" + (holder.empty() ? "unknown process" : holder) +
               "; lock file " + path + "); wait for it to end, or stop it first";
      }
      struct stat held {}, named {};
      if (fstat(fd, &held) != 0 || stat(path.c_str(), &named) != 0 || held.st_ino != named.st_ino ||
          held.st_dev != named.st_dev) {
        close(fd);  // removed (or replaced) by its last holder meanwhile: try again
        continue;
      }
      char host[256] = "?";
      gethostname(host, sizeof host - 1);
      const std::string who = "pid " + std::to_string(getpid()) + " on " + host + ", started " + io::UtcNowIso() + "\n";
      if (ftruncate(fd, 0) != 0 || pwrite(fd, who.data(), who.size(), 0) != static_cast<ssize_t>(who.size())) {
        const int e = errno;
        unlink(path.c_str());
        close(fd);
        return "cannot write the lock file " + path + ": " + std::strerror(e);
      }
      fd_ = fd;
      path_ = path;
      return "";
    }
    return "cannot take the lock file " + path + " (it keeps being replaced)";
  }

  void Release() {
    if (fd_ < 0) return;
    unlink(path_.c_str());  // while held: a waiting process then retries on a new file
    close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
  std::string path_;
};

// --- the sweep file ------------------------------------------------------------------
void WriteSkeleton(const RunPlan& plan, const std::string& path, const std::string& shard = "1/1") {
  const std::string partial = path + ".partial";
  try {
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
    f.Close();  // a failed write shows here, before the file is moved into place
  } catch (...) {
    std::error_code ec;
    fs::remove(partial, ec);
    throw;
  }
  fs::rename(partial, path);
}

void WriteResult(io::H5File& f, const RunPlan& plan, const RunResult& r) {
  if (r.run >= plan.rows || r.outputs.size() != plan.study.outputs.size())
    throw std::logic_error("WriteResult: run " + std::to_string(r.run) + " with " + std::to_string(r.outputs.size()) +
                           " outputs does not fit the plan");
  for (std::size_t o = 0; o < plan.study.outputs.size(); ++o)
    f.WriteElement("/results/" + plan.study.outputs[o], r.run, r.outputs[o]);
  if (!r.message.empty()) f.WriteElementFixedString("/runs/message", r.run, r.message);
  f.WriteElementInt("/runs/status", r.run, r.status);  // the commit marker, last
}

bool FileMatches(const std::string& path, const std::string& hash, std::string* found, bool* readable,
                 std::string* why) {
  try {
    io::H5File f(path, io::H5File::Mode::kRead);
    *readable = f.Exists("/runs/status") && f.Exists("/design/values");
    *found = f.ReadAttrString("/", "study_hash");
    return *found == hash;
  } catch (const std::exception& e) {
    *readable = false;
    if (why) *why = e.what();
    return false;
  }
}

// HDF5 refused to open a file because another process holds its lock
bool IsHdf5LockError(const std::string& why) { return why.find("lock") != std::string::npos; }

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
    if (g_interrupted) break;  // the sweep reports it; --resume replays the rest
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

// --- the journal file -------------------------------------------------------------------
// Writes `s` and makes it durable; false (errno set) if any step fails.
bool WriteDurably(std::FILE* f, const std::string& s) {
  if (std::fwrite(s.data(), 1, s.size(), f) != s.size()) return false;
  if (std::fflush(f) != 0) return false;
  return fdatasync(fileno(f)) == 0;
}

// A new journal at `path` holding the header and `records`, written beside it and
// renamed into place; "" or why it failed.
std::string WriteJournal(const std::string& path, const std::string& hash, const std::vector<RunResult>& records) {
  const std::string tmp = path + ".partial";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) return "cannot create " + tmp + ": " + std::strerror(errno);
  std::string text = JournalHeader(hash) + "\n";
  for (const RunResult& r : records) text += JournalLine(r);
  const bool ok = WriteDurably(f, text);
  const int e = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::remove(tmp.c_str());
    return "cannot write " + tmp + ": " + std::strerror(ok ? errno : e);
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e2 = errno;
    std::remove(tmp.c_str());
    return "cannot rename " + tmp + " to " + path + ": " + std::strerror(e2);
  }
  return "";
}

int SignalExitCode(int sig) { return 128 + sig; }
const char* SignalName(int sig) { return sig == SIGTERM ? "SIGTERM" : "SIGINT (Ctrl-C)"; }

// SIGINT and SIGTERM set g_interrupted for as long as it lives
class InterruptGuard {
 public:
  InterruptGuard() {
    g_interrupted = 0;
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~InterruptGuard() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  InterruptGuard(const InterruptGuard&) = delete;
  InterruptGuard& operator=(const InterruptGuard&) = delete;

 private:
  struct sigaction old_int_ {}, old_term_ {};
};


int RunSweepLocked(const RunPlan& plan, const SweepOptions& o, SweepOutcome* outcome) {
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
  bool journal_ok = false;  // the journal on disk is whole: header and complete, valid records
  if (o.resume) {
    if (!fs::exists(out) && !fs::exists(journal)) {
      std::cerr << "error: --resume: " << out << " does not exist; nothing to resume\n";
      return 2;
    }
    std::string found;
    bool readable = false;
    std::string why_unreadable;
    const bool match = fs::exists(out) && FileMatches(out, plan.hash, &found, &readable, &why_unreadable);
    if (fs::exists(out) && !readable && IsHdf5LockError(why_unreadable)) {
      std::cerr << "error: --resume: " << out << " is open in another program (HDF5 refused to lock it: "
                << why_unreadable << "); close it (an h5py reader, plot_sweep.py) and resume again\n";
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
    const bool have_journal = fs::exists(journal);
    if (have_journal) {
      if (fs::is_directory(journal)) {
        std::cerr << "error: --resume: " << journal << " is a directory, not a sweep journal\n";
        return 2;
      }
      JournalScan js = ScanJournal(journal, plan);
      using H = JournalScan::Header;
      if (js.header == H::kForeign) {
        std::cerr << "error: --resume: " << journal << " belongs to a different study or seed (its header is \""
                  << js.first_line << "\", this study is " << plan.hash << "); refusing to mix them\n";
        return 2;
      }
      if (js.header == H::kDamaged && !(readable && match)) {
        std::cerr << "error: --resume: the header of " << journal << " is damaged (its first line is \""
                  << js.first_line.substr(0, 80) << "\", expected \"" << JournalHeader(plan.hash) << "\"), and "
                  << (fs::exists(out) ? out + " is unreadable" : out + " does not exist")
                  << ", so nothing confirms that its " << js.records.size()
                  << " valid record(s) belong to this study; move the journal away to start over (the file "
                     "is kept), or use --overwrite\n";
        return 2;
      }
      if (js.header == H::kDamaged)
        std::cerr << "sweep: warning: the header of " << journal << " is damaged (first line \""
                  << js.first_line.substr(0, 80) << "\"); " << out
                  << " has this study's hash, so the journal's records are used\n";
      if (js.header == H::kEmpty) std::cerr << "sweep: " << journal << " holds no records (empty or a torn header)\n";
      if (js.ignored)
        std::cerr << "sweep: warning: ignored " << js.ignored << " damaged or invalid record(s) in " << journal
                  << " (bad checksum, or a field out of range for this study); those runs are run again\n";
      if (js.torn) std::cerr << "sweep: " << journal << " ends in a torn record (a kill mid-write); it is dropped\n";
      const bool pristine = js.header == H::kOurs && js.ignored == 0 && !js.torn;
      if (!pristine) {
        // the journal is rewritten whole (header and the valid records); a damaged one
        // is kept beside it for inspection
        if (js.header == H::kDamaged || js.ignored) {
          fs::copy_file(journal, journal + ".damaged", fs::copy_options::overwrite_existing);
          std::cerr << "sweep: the damaged journal is kept as " << journal << ".damaged\n";
        }
        if (const std::string e = WriteJournal(journal, plan.hash, js.records); !e.empty()) {
          std::cerr << "error: --resume: " << e << "\n";
          return 4;
        }
      }
      journaled = std::move(js.records);
      journal_ok = true;
    }
    if (!readable || have_journal) {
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
    WriteSkeleton(plan, out, shard_text);
  }

  // fold earlier records into the file, then append new ones to the journal (created
  // only once the file opened for writing, so a refused open leaves no journal behind)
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
    if (IsHdf5LockError(e.what())) {
      std::cerr << "error: " << out << " is open in another program, so HDF5 refuses to open it for writing ("
                << e.what() << "); close it (an h5py reader, plot_sweep.py, haulsim stats) and run again\n";
      return 2;
    }
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  }
  if (!journal_ok) {
    if (const std::string e = WriteJournal(journal, plan.hash, {}); !e.empty()) {
      std::cerr << "error: " << e << "\n";
      return 4;
    }
  }
  std::FILE* jf = std::fopen(journal.c_str(), "a");
  if (!jf) {
    std::cerr << "error: cannot open " << journal << " for writing: " << std::strerror(errno) << "\n";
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
  std::string writer_error, journal_error;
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
      std::lock_guard<std::mutex> lk(mu);
      writer_error = e.what();
      stop = true;
    }
  });

  bool aborted = false;
  std::string abort_msg;
  const long n_pending = static_cast<long>(pending.size());
  // no more threads than runs to do (the results do not depend on the thread count)
  const int team = static_cast<int>(std::max<long>(1, std::min<long>(threads, n_pending)));
#pragma omp parallel for schedule(dynamic, 1) num_threads(team)
  for (long i = 0; i < n_pending; ++i) {
    if (stop || g_interrupted) continue;
    RunResult r = ExecuteRun(plan, pending[static_cast<std::size_t>(i)]);
    {
      std::lock_guard<std::mutex> lk(mu);
      if (!journal_error.empty()) continue;  // the journal failed: this run does not count
      // a run counts as finished only once its record is on disk
      if (!WriteDurably(jf, JournalLine(r))) {
        journal_error = std::strerror(errno);
        stop = true;
        continue;
      }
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
  {
    std::lock_guard<std::mutex> lk(mu);
    finished = true;
  }
  cv.notify_one();
  writer.join();
  std::fclose(jf);
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!o.quiet) Progress(done_count - already, failed_count, total - already, elapsed, tty, true);
  if (!journal_error.empty()) {
    std::cerr << "error: cannot write the journal " << journal << ": " << journal_error << "; the sweep stopped. "
              << done_count << " of " << total << " runs are safely recorded; free space (or fix the file system) and "
              << "continue with --resume\n";
    return 4;
  }
  if (!writer_error.empty()) {
    std::cerr << "error: writing " << out << ": " << writer_error << " (the journal " << journal
              << " keeps every finished run; free space and continue with --resume)\n";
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
  const auto interrupted = [&](const std::string& where) {
    const int sig = g_interrupted;
    report();
    std::cerr << "sweep: interrupted by " << SignalName(sig) << where << "; " << done_count << " of " << total
              << " runs are in " << out << "; continue with --resume\n";
    return SignalExitCode(sig);
  };
  if (g_interrupted) return interrupted("");
  if (aborted) {
    report();
    std::cerr << "error: on_failure = \"abort\": " << abort_msg << "\n";
    return 3;
  }
  if (done_count == total) {
    if (o.shards > 1) {  // a shard: histories and statistics come with the merge
      fs::remove(journal);
      if (!o.quiet)
        std::cerr << "sweep: shard " << o.shard << "/" << o.shards << " complete; "
                  << (o.merged_for_you ? "rank 0 merges the parts when every rank is done"
                                       : "join the parts with `haulsim merge`")
                  << "\n";
      report();
      return tally.failed ? 3 : 0;
    }
    try {
      WriteHistories(plan, out, o.quiet);
    } catch (const std::exception& e) {
      std::cerr << "error: writing kept histories to " << out << ": " << e.what() << "\n";
      return 4;
    }
    if (g_interrupted) return interrupted(" while the kept histories were replayed (every run is done)");
    // The statistics are written into the file in place, so the journal stays until
    // they are: a kill while they are written may leave the file unreadable, and the
    // resume rebuilds it from the journal (and writes the statistics again).
    try {
      ComputeStatistics(out, "", false);
    } catch (const std::exception& e) {
      std::cerr << "error: statistics of " << out << ": " << e.what() << "; every run is in " << out
                << ", `--resume` writes the statistics again\n";
      return 4;
    }
    fs::remove(journal);  // everything is in the HDF5 file
    if (!o.quiet) std::cerr << "sweep: statistics written; print them with `haulsim stats " << out << "`\n";
    if (tally.failed == tally.runs && tally.runs > 0)
      std::cerr << "sweep: every run failed (exit 3); the reasons are above and in /runs/message\n";
  }
  report();
  return tally.failed ? 3 : 0;
}

}  // namespace

int RunSweep(const RunPlan& plan, const SweepOptions& o, SweepOutcome* outcome) {
  const std::string& out = o.output;
  if (o.resume && o.overwrite) {
    std::cerr << "error: --resume and --overwrite exclude each other: --resume continues the sweep in " << out
              << ", --overwrite replaces it with a new one\n";
    return 2;
  }
  if (o.threads < 0 || o.threads > kMaxThreads) {
    std::cerr << "error: --threads " << o.threads << ": allowed are 1 to " << kMaxThreads
              << " worker threads, or 0 for all cores (" << omp_get_max_threads() << " here)\n";
    return 2;
  }
  if (o.shards < 1 || o.shard < 1 || o.shard > o.shards) {
    std::cerr << "error: shard " << o.shard << "/" << o.shards << ": expected k/N with 1 <= k <= N\n";
    return 2;
  }
  std::error_code ec;
  const fs::path out_dir = fs::absolute(out, ec).parent_path();
  if (out.empty() || ec || !fs::is_directory(out_dir)) {
    std::cerr << "error: " << out << ": output directory " << out_dir << " does not exist\n";
    return 4;
  }
  if (fs::is_directory(out)) {
    std::cerr << "error: -o " << out << " is a directory; give the sweep file to write, e.g. " << (fs::path(out) / "sweep.h5").string()
              << "\n";
    return 2;
  }
  InterruptGuard signals;  // from here on SIGINT and SIGTERM stop the sweep cleanly
  SweepLock lock;
  bool refused = false;
  if (const std::string e = lock.Acquire(out + ".lock", out, &refused); !e.empty()) {
    std::cerr << "error: " << e << "\n";
    return refused ? 2 : 4;
  }
  try {
    return RunSweepLocked(plan, o, outcome);
  } catch (const fs::filesystem_error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  } catch (const io::Hdf5Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 4;
  } catch (const io::InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory while running the sweep into " << out << "\n";
    return 4;
  }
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
  if (!fs::is_directory(fs::absolute(output).parent_path())) {
    std::cerr << "error: merge: " << output << ": output directory " << fs::absolute(output).parent_path()
              << " does not exist\n";
    return 4;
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
    std::error_code ec;
    fs::remove(tmp, ec);
    std::cerr << "error: merge: " << e.what() << "\n";
    // an error writing the merged file is an output error; anything else is about the parts
    const bool writing = dynamic_cast<const io::Hdf5Error*>(&e) && std::string(e.what()).find(tmp) != std::string::npos;
    return writing ? 4 : 2;
  }
  try {
    if (!allow_missing) WriteHistories(plan, tmp, quiet);
    ComputeStatistics(tmp, "", false);
    fs::rename(tmp, output);
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(tmp, ec);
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
