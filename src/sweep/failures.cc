#include "sweep/failures.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <sstream>

#include "io/hdf5_file.h"

namespace haulsim::sweep {
namespace {

bool WordChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
bool Digit(char c) { return std::isdigit(static_cast<unsigned char>(c)) != 0; }

// The length of a number starting at s[i] (0 if none): [sign] [digits] [. digits]
// [e [sign] digits], or [sign] nan / inf as a whole word; never inside a word
// ("MT2", "run_3", "h5").
std::size_t NumberAt(const std::string& s, std::size_t i) {
  if (i > 0 && WordChar(s[i - 1])) return 0;
  const auto at = [&](std::size_t k) { return k < s.size() ? s[k] : '\0'; };
  std::size_t k = i;
  if (at(k) == '-' || at(k) == '+') ++k;
  // nan, inf
  for (const char* word : {"nan", "inf"}) {
    std::size_t n = 0;
    while (word[n] && std::tolower(static_cast<unsigned char>(at(k + n))) == word[n]) ++n;
    if (!word[n] && !WordChar(at(k + n))) return k + n - i;
  }
  const std::size_t start = k;
  while (Digit(at(k))) ++k;
  if (at(k) == '.' && Digit(at(k + 1))) {
    ++k;
    while (Digit(at(k))) ++k;
  }
  if (k == start) return 0;  // no digits (a lone sign or dot)
  if (at(k) == 'e' || at(k) == 'E') {
    std::size_t e = k + 1;
    if (at(e) == '-' || at(e) == '+') ++e;
    if (Digit(at(e))) {
      while (Digit(at(e))) ++e;
      k = e;
    }
  }
  return k - i;
}

}  // namespace

std::string MaskNumbers(const std::string& message) {
  std::string out;
  for (std::size_t i = 0; i < message.size();) {
    const std::size_t n = NumberAt(message, i);
    if (n > 0) {
      out += '#';
      i += n;
    } else {
      out += message[i++];
    }
  }
  return out;
}

RunTally TallyRuns(const std::vector<double>& status, const std::vector<std::string>& messages, std::size_t shown) {
  RunTally t;
  t.runs = status.size();
  std::map<std::string, std::size_t> index;  // key -> group
  for (std::size_t i = 0; i < status.size(); ++i) {
    if (status[i] > 0) {
      ++t.done;
      continue;
    }
    if (!(status[i] < 0)) {
      ++t.pending;
      continue;
    }
    ++t.failed;
    const std::string msg = i < messages.size() && !messages[i].empty() ? messages[i] : "(no message)";
    const std::string key = MaskNumbers(msg);
    auto it = index.find(key);
    if (it == index.end()) {
      it = index.emplace(key, t.groups.size()).first;
      t.groups.push_back(FailureGroup{key, msg, 0, {}});
    }
    FailureGroup& g = t.groups[it->second];
    ++g.count;
    if (g.first_runs.size() < shown) g.first_runs.push_back(i);
  }
  // groups were made in order of their first run; the largest first, stably
  std::stable_sort(t.groups.begin(), t.groups.end(),
                   [](const FailureGroup& a, const FailureGroup& b) { return a.count > b.count; });
  return t;
}

RunTally TallyRunsOfFile(const std::string& path, std::size_t shown) {
  const io::H5File f(path, io::H5File::Mode::kRead);
  const std::vector<double> status = f.ReadVector("/runs/status");
  // only the failed runs' messages are read: the dataset is 512 bytes a run
  std::vector<std::uint64_t> failed;
  for (std::size_t i = 0; i < status.size(); ++i)
    if (status[i] < 0) failed.push_back(i);
  const std::vector<std::string> messages =
      f.Exists("/runs/message") ? f.ReadStringsAt("/runs/message", failed) : std::vector<std::string>{};
  return TallyRuns(status, messages, shown);
}

std::string FailureReport(const RunTally& t, std::size_t of, const std::string& prefix) {
  if (t.failed == 0) return {};
  std::ostringstream os;
  os << prefix << t.failed << " of " << of << (of == 1 ? " run" : " runs") << " failed:\n";
  for (const FailureGroup& g : t.groups) {
    os << "  " << g.count << (g.count == 1 ? " run" : " runs") << " ("
       << (g.count > g.first_runs.size() ? "first: " : g.count == 1 ? "run " : "runs ");
    for (std::size_t k = 0; k < g.first_runs.size(); ++k) os << (k ? ", " : "") << g.first_runs[k];
    os << "): " << g.example << "\n";
  }
  return os.str();
}

}  // namespace haulsim::sweep
