// Small CSV reader for route, schedule and measured-data files: a header row of
// column names, '#' comment lines, numeric cells (an empty cell is NaN). Errors name
// the file, line and column.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "engine/controls.h"
#include "engine/route.h"
#include "io/input_error.h"

namespace haulsim::io {

struct CsvTable {
  std::string path;
  std::vector<std::string> names;
  std::vector<std::vector<double>> columns;  // columns[c][row]
  std::vector<int> line;                     // file line of each row (1-based)
  int header_line = 0;                       // file line of the header row
  int Column(const std::string& name) const;  // -1 if absent
  std::size_t rows() const { return line.size(); }
};

// With `nan_cells`, a cell reading "nan" (any case) is taken as NaN like an empty
// cell, so that the caller can name the channel it breaks; otherwise it is an error.
CsvTable ReadCsv(const std::string& path, bool nan_cells = false);

// Route CSV: position_m (or position_km), elevation_m (or grade_permille),
// curve_radius_m (0 or empty: tangent), speed_limit_kmh. See docs/scenario.md.
Route ReadRouteCsv(const std::string& path);

// Control schedule CSV: time_s or position_m, then traction, dynamic_brake.
// `lines`, if given, receives the file line of every entry.
ControlSchedule ReadScheduleCsv(const std::string& path, std::vector<int>* lines = nullptr);
// Writes `text` to path.partial and renames it to `path` once it is all on disk, so
// an existing `path` is only ever replaced by a whole file; on failure removes the
// partial file and throws InputError naming `path` and why.
void WriteTextFile(const std::string& path, const std::string& text);
// Writes a time schedule that replays `record` exactly (17 significant digits), as
// WriteTextFile.
void WriteScheduleCsv(const std::string& path, const ControlRecord& record, const std::string& recorded_by = "haulsim run");

}  // namespace haulsim::io
