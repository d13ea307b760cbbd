// TOML reading shared by the scenario and study readers: includes and deep merge,
// --set overrides, a schema-checking table reader that records every value in force
// (defaults included) and rejects unknown keys, and a TOML emitter with shortest
// round-trip numbers. Messages name file and line (or --set), key, value and range.
#pragma once

#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#define TOML_EXCEPTIONS 1
#include <toml++/toml.h>

#include "io/input_error.h"

namespace haulsim::io {

std::string ReadText(const std::string& path);
toml::table ParseToml(const std::string& path);
// What a file looks like, for messages that point to the right subcommand: "hdf5"
// (an HDF5 file), or by its top-level keys "study" (scenario with parameter, design,
// samples or outputs), "calibration" (model and campaign), "scenario" (consist, route
// or vehicle_types); "" if none of these (or not readable TOML).
std::string TomlFileKind(const std::string& path);
// Parses TOML text; `path` names it in messages.
toml::table ParseTomlText(const std::string& text, const std::string& path);
void MergeInto(toml::table& dst, toml::table& src);
// Loads a file with its `include`s (relative to the including file; the file's own
// keys override what it includes).
toml::table LoadWithIncludes(const std::string& path, int depth = 0);
// The same for a table already parsed from `path` (which names its directory).
toml::table ResolveIncludes(toml::table self, const std::string& path, int depth = 0);
// Applies "dotted.path=value" (the value parsed as TOML; a bare word is a string).
void ApplyOverride(toml::table& root, const std::string& spec);
void EmitValue(std::ostream& os, const toml::node& n);
void EmitTable(std::ostream& os, const toml::table& t, const std::string& name);

// Reads one table, recording defaults into the resolved output and rejecting keys
// it does not know.
class Reader {
 public:
  Reader(toml::table* in, toml::table* out, std::string prefix, std::string file)
      : in_(in), out_(out), prefix_(std::move(prefix)), file_(std::move(file)) {}

  std::string Key(const std::string& k) const {
    if (k.empty()) return prefix_;
    return prefix_.empty() ? k : prefix_ + "." + k;
  }

  std::string Where(const toml::node* n) const {
    if (n && n->source().path) return *n->source().path + ":" + std::to_string(n->source().begin.line);
    if (n) return "--set";
    if (in_ && in_->source().path)
      return *in_->source().path + ":" + std::to_string(in_->source().begin.line);
    return file_;
  }

  [[noreturn]] void Fail(const toml::node* n, const std::string& key, const std::string& what) const {
    throw InputError(Where(n) + ": " + Key(key) + " " + what);
  }

  // A bad value is reported at Done(), after unknown keys: a misspelt key that
  // leaves another value out of range is reported as the misspelling.
  void Defer(const toml::node* n, const std::string& key, const std::string& what) {
    if (deferred_.empty()) deferred_ = Where(n) + ": " + Key(key) + " " + what;
  }

  // "= value" as written, for messages
  static std::string Shown(const toml::node* n) {
    std::ostringstream os;
    EmitValue(os, *n);
    return os.str();
  }

  bool Has(const std::string& k) const { return in_ && in_->get(k); }

  double Num(const std::string& k, std::optional<double> def, double lo, double hi, const char* unit,
             bool lo_open = false, bool hi_open = false) {
    seen_.insert(k);
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    double v;
    if (!n) {
      if (!def) Fail(nullptr, k, std::string("is required (a number in ") + unit + ")");
      v = *def;
    } else {
      if (!n->is_number()) Fail(n, k, "= " + Shown(n) + std::string(" must be a number (") + unit + ")");
      v = *n->value<double>();
    }
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
    if (!ok) {
      std::ostringstream os;
      os << "= " << v << " is not allowed: must be in " << (lo_open ? "(" : "[") << lo << ", " << hi
         << (hi_open ? ")" : "]") << " " << unit;
      Defer(n, k, os.str());
      if (def) v = *def;
    }
    out_->insert_or_assign(k, v);
    return v;
  }

  int Int(const std::string& k, int def, int lo, int hi) {
    seen_.insert(k);
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    std::int64_t v = def;
    if (n) {
      if (!n->is_integer()) Fail(n, k, "= " + Shown(n) + " must be an integer");
      v = *n->value<std::int64_t>();
    }
    if (v < lo || v > hi)
      Fail(n, k, "= " + std::to_string(v) + " is not allowed: must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
    out_->insert_or_assign(k, v);
    return static_cast<int>(v);
  }

  bool Bool(const std::string& k, bool def) {
    seen_.insert(k);
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    bool v = def;
    if (n) {
      if (!n->is_boolean()) Fail(n, k, "= " + Shown(n) + " must be true or false");
      v = *n->value<bool>();
    }
    out_->insert_or_assign(k, v);
    return v;
  }

  std::string Str(const std::string& k, std::optional<std::string> def, const std::vector<std::string>& allowed = {}) {
    seen_.insert(k);
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    std::string v;
    if (!n) {
      if (!def) Fail(nullptr, k, "is required (a string)");
      v = *def;
    } else {
      if (!n->is_string()) Fail(n, k, "= " + Shown(n) + " must be a string");
      v = *n->value<std::string>();
    }
    if (!allowed.empty()) {
      bool ok = false;
      std::string list;
      for (const std::string& a : allowed) {
        ok = ok || a == v;
        list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
      }
      if (!ok) {
        Defer(n, k, "= \"" + v + "\" is not allowed: must be one of " + list);
        if (def) v = *def;
      }
    }
    out_->insert_or_assign(k, v);
    return v;
  }

  // Array of numbers (units converted by the caller).
  std::vector<double> Numbers(const std::string& k, const char* unit) {
    seen_.insert(k);
    std::vector<double> v;
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    toml::array arr;
    if (n) {
      if (!n->is_array()) Fail(n, k, std::string("must be an array of numbers (") + unit + ")");
      for (const auto& e : *n->as_array()) {
        if (!e.is_number()) Fail(n, k, std::string("must be an array of numbers (") + unit + ")");
        v.push_back(*e.value<double>());
        arr.push_back(v.back());
      }
    }
    out_->insert_or_assign(k, std::move(arr));
    return v;
  }

  // Array of [x, y] pairs (a table); x must increase strictly.
  std::vector<std::pair<double, double>> Pairs(const std::string& k, const char* units) {
    seen_.insert(k);
    std::vector<std::pair<double, double>> v;
    const toml::node* n = in_ ? in_->get(k) : nullptr;
    toml::array arr;
    if (n) {
      const std::string form = std::string("must be an array of [x, y] number pairs (") + units + ")";
      if (!n->is_array()) Fail(n, k, form);
      for (const auto& e : *n->as_array()) {
        const toml::array* p = e.as_array();
        if (!p || p->size() != 2 || !(*p)[0].is_number() || !(*p)[1].is_number()) Fail(n, k, form);
        v.emplace_back(*(*p)[0].value<double>(), *(*p)[1].value<double>());
        if (v.size() > 1 && !(v.back().first > v[v.size() - 2].first))
          Fail(n, k, "abscissae must increase strictly (point " + std::to_string(v.size()) + ")");
        arr.push_back(toml::array{v.back().first, v.back().second});
      }
    }
    out_->insert_or_assign(k, std::move(arr));
    return v;
  }

  Reader Sub(const std::string& k) {
    seen_.insert(k);
    toml::node* n = in_ ? in_->get(k) : nullptr;
    if (n && !n->is_table()) Fail(n, k, "must be a table");
    out_->insert_or_assign(k, toml::table{});
    return Reader(n ? n->as_table() : nullptr, out_->get(k)->as_table(), Key(k), file_);
  }

  std::vector<std::string> Keys() const {
    std::vector<std::string> v;
    if (in_)
      for (auto&& [key, node] : *in_) v.emplace_back(key.str());
    return v;
  }

  const toml::node* Node(const std::string& k) const { return in_ ? in_->get(k) : nullptr; }
  void Put(const std::string& k, toml::array&& a) { out_->insert_or_assign(k, std::move(a)); }
  void Ignore(const std::string& k) { seen_.insert(k); }
  // Leaves a key out of the resolved output (a value another key replaces).
  void Unrecord(const std::string& k) { out_->erase(k); }

  // Unknown keys are errors (a misspelt key silently ignored is a wrong study).
  void Done() const {
    if (!in_) return;
    for (auto&& [key, node] : *in_) {
      const std::string k(key.str());
      if (seen_.count(k)) continue;
      std::string known;
      for (const std::string& s : seen_) known += (known.empty() ? "" : ", ") + s;
      throw InputError(Where(&node) + ": unknown key '" + Key(k) + "'" +
                       (known.empty() ? std::string() : " (allowed here: " + known + ")"));
    }
    if (!deferred_.empty()) throw InputError(deferred_);
  }

 private:
  toml::table* in_;
  toml::table* out_;
  std::string prefix_;
  std::string file_;
  std::set<std::string> seen_;
  std::string deferred_;
};


}  // namespace haulsim::io
