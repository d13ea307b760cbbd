#include "io/toml_reader.h"

#include <charconv>
#include <filesystem>
#include <fstream>

namespace haulsim::io {
namespace fs = std::filesystem;


std::string ReadText(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path + ": is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open scenario file");
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

toml::table ParseToml(const std::string& path) {
  if (!fs::exists(path)) throw InputError(path + ": file not found");
  return ParseTomlText(ReadText(path), path);
}

toml::table ParseTomlText(const std::string& text, const std::string& path) {
  try {
    return toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << path << ":" << e.source().begin.line << ": TOML syntax error: " << e.description();
    throw InputError(os.str());
  }
}

// Deep merge: tables merge key by key, anything else in `src` replaces `dst`.
// Nodes are moved so that they keep their source file and line for messages.
void MergeInto(toml::table& dst, toml::table& src) {
  for (auto&& [k, v] : src) {
    toml::node* d = dst.get(k.str());
    if (d && d->is_table() && v.is_table()) {
      MergeInto(*d->as_table(), *v.as_table());
    } else {
      dst.insert_or_assign(k.str(), std::move(v));
    }
  }
}

// Loads a file with its includes (each relative to the including file); the file's
// own keys override what it includes.
toml::table LoadWithIncludes(const std::string& path, int depth) {
  if (depth > 8) throw InputError(path + ": includes nested deeper than 8 levels (a cycle?)");
  return ResolveIncludes(ParseToml(path), path, depth);
}

toml::table ResolveIncludes(toml::table self, const std::string& path, int depth) {
  toml::table merged;
  if (toml::node* inc = self.get("include")) {
    std::vector<std::string> files;
    if (inc->is_string()) {
      files.push_back(*inc->value<std::string>());
    } else if (inc->is_array()) {
      for (auto& e : *inc->as_array()) {
        if (!e.is_string())
          throw InputError(path + ":" + std::to_string(e.source().begin.line) +
                           ": include: every entry must be a file name string");
        files.push_back(*e.value<std::string>());
      }
    } else {
      throw InputError(path + ":" + std::to_string(inc->source().begin.line) +
                       ": include must be a file name or an array of file names");
    }
    const fs::path dir = fs::path(path).parent_path();
    for (const std::string& f : files) {
      const std::string p = (dir / f).lexically_normal().string();
      if (!fs::exists(p))
        throw InputError(path + ":" + std::to_string(inc->source().begin.line) + ": include \"" + f +
                         "\": file not found (looked for " + p + ")");
      if (fs::is_directory(p))
        throw InputError(path + ":" + std::to_string(inc->source().begin.line) + ": include \"" + f + "\": " + p +
                         " is a directory, not a file");
      toml::table lib = LoadWithIncludes(p, depth + 1);
      MergeInto(merged, lib);
    }
    self.erase("include");
  }
  MergeInto(merged, self);
  return merged;
}

void ApplyOverride(toml::table& root, const std::string& spec) {
  const auto eq = spec.find('=');
  if (eq == std::string::npos || eq == 0)
    throw InputError("--set " + spec + ": expected path=value, e.g. --set draft_gears.MT2.slack_mm=12");
  const std::string path = spec.substr(0, eq);
  const std::string value = spec.substr(eq + 1);
  std::vector<std::string> parts;
  std::stringstream ss(path);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw InputError("--set " + spec + ": empty component in path '" + path + "'");
    parts.push_back(p);
  }
  toml::table* t = &root;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table())
      throw InputError("--set " + spec + ": '" + parts[i] + "' is a value, not a table, so '" + path +
                       "' does not exist");
    t = n->as_table();
  }
  if (toml::node* old = t->get(parts.back()); old && (old->is_table() || old->is_array()) &&
                                              value.find_first_of("[{") != 0)
    throw InputError("--set " + spec + ": '" + path + "' is a table or array; --set changes scalars");
  // the value is parsed as TOML (number, bool, string, array); a bare word is a string
  try {
    toml::table v = toml::parse("v = " + value);
    t->insert_or_assign(parts.back(), std::move(*v.get("v")));
  } catch (const toml::parse_error&) {
    t->insert_or_assign(parts.back(), value);
  }
}

// TOML emitter for the resolved scenario: numbers in their shortest round-trip form
// (std::to_chars), so 9.8 prints as 9.8 and every value reads back bit for bit.
// Strings go through toml++'s formatter, which escapes every character TOML does not
// allow raw (quotes, backslashes, control characters); always as a basic "..." string.
void EmitString(std::ostream& os, const std::string& text) {
  os << toml::toml_formatter(toml::value<std::string>(text), toml::format_flags::allow_unicode_strings);
}

// A key as written: bare if TOML allows it bare, else a quoted string.
void EmitKey(std::ostream& os, std::string_view key) {
  bool bare = !key.empty();
  for (char c : key)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-')) bare = false;
  if (bare)
    os << key;
  else
    EmitString(os, std::string(key));
}

void EmitValue(std::ostream& os, const toml::node& n) {
  if (n.is_string()) {
    EmitString(os, *n.value<std::string>());
  } else if (n.is_integer()) {
    os << *n.value<std::int64_t>();
  } else if (n.is_floating_point()) {
    const double v = *n.value<double>();
    char buf[64];
    auto res = std::to_chars(buf, buf + sizeof buf, v);
    std::string t(buf, res.ptr);
    if (t.find_first_of(".en") == std::string::npos) t += ".0";
    os << t;
  } else if (n.is_boolean()) {
    os << (*n.value<bool>() ? "true" : "false");
  } else if (n.is_array()) {
    os << "[";
    bool first = true;
    for (const auto& e : *n.as_array()) {
      os << (first ? "" : ", ");
      EmitValue(os, e);
      first = false;
    }
    os << "]";
  }
}


// Writes the keys of one table (not its sub-tables) under `header_line` ("" for the
// root); the header is written before the first key, or at the end with `always`.
void EmitKeys(std::ostream& os, const toml::table& t, const std::string& header_line, bool always) {
  bool header = header_line.empty();
  for (auto&& [k, v] : t) {
    if (v.is_table() || v.is_array_of_tables()) continue;
    if (!header) {
      os << "\n" << header_line << "\n";
      header = true;
    }
    EmitKey(os, k.str());
    os << " = ";
    EmitValue(os, v);
    os << "\n";
  }
  if (!header && always) os << "\n" << header_line << "\n";
}

void EmitTable(std::ostream& os, const toml::table& t, const std::string& name) {
  EmitKeys(os, t, name.empty() ? std::string() : "[" + name + "]", false);
  for (auto&& [k, v] : t) {
    if (!v.is_table()) continue;
    const std::string sub = name.empty() ? std::string(k.str()) : name + "." + std::string(k.str());
    if (v.as_table()->empty()) {
      os << "\n[" << sub << "]\n";
      continue;
    }
    EmitTable(os, *v.as_table(), sub);
  }
  // arrays of tables: [[name.key]] sections (their own sub-tables are not nested here)
  for (auto&& [k, v] : t) {
    if (!v.is_array_of_tables() || v.as_array()->empty()) continue;
    const std::string sub = name.empty() ? std::string(k.str()) : name + "." + std::string(k.str());
    for (const auto& e : *v.as_array()) EmitKeys(os, *e.as_table(), "[[" + sub + "]]", true);
  }
}

std::string TomlFileKind(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return "";
  {
    std::ifstream in(path, std::ios::binary);
    char sig[8] = {};
    in.read(sig, sizeof sig);
    if (in.gcount() == 8 && std::string(sig, 8) == std::string("\x89HDF\r\n\x1a\n", 8)) return "hdf5";
  }
  try {
    const toml::table t = toml::parse(ReadText(path), path);
    if (t.contains("scenario") && (t.contains("parameter") || t.contains("design") || t.contains("samples") ||
                                   t.contains("outputs")))
      return "study";
    if (t.contains("model") && t.contains("campaign")) return "calibration";
    if (t.contains("consist") || t.contains("route") || t.contains("vehicle_types")) return "scenario";
  } catch (const std::exception&) {
  }
  return "";
}

}  // namespace haulsim::io
