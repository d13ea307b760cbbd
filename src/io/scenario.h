// Scenario files (TOML): one trip's consist, vehicle types, draft gears, route,
// initial conditions, driving, solver and output options. Every key, unit, default
// and range is documented in docs/scenario.md; this reader is the authority it
// describes. Errors name the file and line, the dotted key, the value and what is
// allowed.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include "engine/train_model.h"

namespace haulsim::io {

// Routes already read, by resolved path (shared read-only: Route copies share data).
using RouteCache = std::map<std::string, Route>;

struct ScenarioOptions {
  // --set overrides, "dotted.path=value", applied after includes and before reading.
  std::vector<std::string> overrides;
  // if set, route files are read once and kept here
  RouteCache* routes = nullptr;
};

struct Scenario {
  TrainModel model;
  std::string path;           // the scenario file
  std::string text;           // its text as given
  std::string resolved_toml;  // every value in force, as TOML (what --print-config prints)
  bool write_history = true;
  std::string layout;         // canonical layout string
};

// Reads, merges includes, applies overrides, fills defaults, validates. Throws
// io::InputError (io/input_error.h) with a message naming file, key and allowed values.
Scenario LoadScenario(const std::string& path, const ScenarioOptions& options = {});
// The same from scenario text (e.g. a resolved scenario stored in a sweep file);
// `path` names the source in messages and its directory anchors relative paths.
Scenario LoadScenarioText(const std::string& text, const std::string& path, const ScenarioOptions& options = {});

}  // namespace haulsim::io
