#include "io/csv.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "engine/units.h"

namespace haulsim::io {
namespace {

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream is(line);
  while (std::getline(is, cell, ',')) out.push_back(Trim(cell));
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

bool IsNanWord(const std::string& s) {
  return s.size() == 3 && (s[0] == 'n' || s[0] == 'N') && (s[1] == 'a' || s[1] == 'A') &&
         (s[2] == 'n' || s[2] == 'N');
}

[[noreturn]] void Fail(const std::string& path, int line, const std::string& what) {
  std::ostringstream os;
  os << path;
  if (line > 0) os << ":" << line;
  os << ": " << what;
  throw InputError(os.str());
}

}  // namespace

int CsvTable::Column(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

CsvTable ReadCsv(const std::string& path, bool nan_cells) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) Fail(path, 0, "is a directory, not a CSV file");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, 0, std::string("cannot open file (") + std::strerror(errno) + ")");
  CsvTable t;
  t.path = path;
  std::string raw;
  int ln = 0;
  while (std::getline(in, raw)) {
    ++ln;
    // a UTF-8 byte order mark (as spreadsheet programs write) is not part of the header
    if (ln == 1 && raw.compare(0, 3, "\xEF\xBB\xBF") == 0) raw.erase(0, 3);
    if (const auto nul = raw.find('\0'); nul != std::string::npos)
      Fail(path, ln, "a NUL byte (character " + std::to_string(nul + 1) +
                         " of the line); a CSV file holds text: numbers and column names only");
    const std::string line = Trim(raw);
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells = Split(line);
    if (t.names.empty()) {
      t.names = cells;
      t.header_line = ln;
      t.columns.assign(cells.size(), {});
      for (std::size_t c = 0; c < cells.size(); ++c) {
        if (cells[c].empty()) Fail(path, ln, "empty column name in the header row");
        for (std::size_t d = 0; d < c; ++d)
          if (cells[d] == cells[c])
            Fail(path, ln, "column '" + cells[c] + "' appears twice in the header row (columns " + std::to_string(d + 1) +
                               " and " + std::to_string(c + 1) + "); each column may appear once");
      }
      continue;
    }
    if (cells.size() > t.names.size())
      Fail(path, ln, "row has " + std::to_string(cells.size()) + " cells but the header names " +
                         std::to_string(t.names.size()) + " columns");
    cells.resize(t.names.size());
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v = std::nan("");
      if (!cells[c].empty() && !(nan_cells && IsNanWord(cells[c]))) {
        char* end = nullptr;
        errno = 0;
        v = std::strtod(cells[c].c_str(), &end);
        if (end == cells[c].c_str() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
          Fail(path, ln, "column '" + t.names[c] + "': '" + cells[c] + "' is not a number");
      }
      t.columns[c].push_back(v);
    }
    t.line.push_back(ln);
  }
  if (t.names.empty()) Fail(path, 0, "file is empty (expected a header row)");
  return t;
}

Route ReadRouteCsv(const std::string& path) {
  const CsvTable t = ReadCsv(path);
  const int c_pos_m = t.Column("position_m"), c_pos_km = t.Column("position_km");
  const int c_elev = t.Column("elevation_m"), c_grade = t.Column("grade_permille");
  const int c_rad = t.Column("curve_radius_m"), c_lim = t.Column("speed_limit_kmh");
  for (const std::string& n : t.names) {
    if (n != "position_m" && n != "position_km" && n != "elevation_m" && n != "grade_permille" &&
        n != "curve_radius_m" && n != "speed_limit_kmh")
      Fail(path, 0, "unknown column '" + n +
                        "' (allowed: position_m or position_km, elevation_m or grade_permille, "
                        "curve_radius_m, speed_limit_kmh)");
  }
  if ((c_pos_m < 0) == (c_pos_km < 0)) Fail(path, 0, "needs exactly one of the columns position_m, position_km");
  if ((c_elev < 0) == (c_grade < 0)) Fail(path, 0, "needs exactly one of the columns elevation_m, grade_permille");
  if (c_lim < 0) Fail(path, 0, "needs the column speed_limit_kmh");
  if (t.rows() < 2) Fail(path, 0, "a route needs at least 2 rows");
  std::vector<RoutePoint> pts(t.rows());
  double z = 0.0;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const int ln = t.line[r];
    RoutePoint& p = pts[r];
    p.position_m = c_pos_m >= 0 ? t.columns[c_pos_m][r] : units::KmToM(t.columns[c_pos_km][r]);
    if (std::isnan(p.position_m)) Fail(path, ln, "position is empty");
    if (r > 0 && !(p.position_m > pts[r - 1].position_m)) {
      std::ostringstream os;
      os << "position " << p.position_m << " m does not increase (previous row: " << pts[r - 1].position_m
         << " m); route positions must increase strictly";
      Fail(path, ln, os.str());
    }
    if (c_elev >= 0) {
      p.elevation_m = t.columns[c_elev][r];
      if (std::isnan(p.elevation_m)) Fail(path, ln, "elevation_m is empty");
      // the same limit as grade_permille: the grade from the previous row to this one
      if (r > 0) {
        const double g = 1000.0 * (p.elevation_m - pts[r - 1].elevation_m) / (p.position_m - pts[r - 1].position_m);
        if (!(std::abs(g) <= 100.0)) {
          std::ostringstream os;
          os << "elevation_m " << p.elevation_m << " after " << pts[r - 1].elevation_m << " m on line " << t.line[r - 1]
             << " over " << p.position_m - pts[r - 1].position_m << " m is a grade of " << g
             << " per mille (allowed: [-100, 100])";
          Fail(path, ln, os.str());
        }
      }
    } else {
      // grade_permille holds from this row to the next
      if (r > 0) {
        const double g = t.columns[c_grade][r - 1];
        if (std::isnan(g)) Fail(path, t.line[r - 1], "grade_permille is empty");
        if (std::abs(g) > 100.0) Fail(path, t.line[r - 1], "grade_permille " + std::to_string(g) + " (allowed: [-100, 100])");
        z += units::PermilleToGrade(g) * (p.position_m - pts[r - 1].position_m);
      }
      p.elevation_m = z;
    }
    const double rad = c_rad >= 0 ? t.columns[c_rad][r] : 0.0;
    p.curve_radius_m = std::isnan(rad) ? 0.0 : rad;
    if (p.curve_radius_m < 0.0 || (p.curve_radius_m > 0.0 && p.curve_radius_m < 50.0)) {
      std::ostringstream os;
      os << "curve_radius_m " << p.curve_radius_m << " (allowed: 0 or empty for tangent, or >= 50 m)";
      Fail(path, ln, os.str());
    }
    const double lim = t.columns[c_lim][r];
    if (!(lim > 0.0 && lim <= 400.0)) {
      std::ostringstream os;
      os << "speed_limit_kmh " << lim << " (allowed: (0, 400] km/h)";
      Fail(path, ln, os.str());
    }
    p.speed_limit_mps = units::KmhToMps(lim);
  }
  return Route(std::move(pts));
}

ControlSchedule ReadScheduleCsv(const std::string& path, std::vector<int>* lines) {
  const CsvTable t = ReadCsv(path);
  const int c_t = t.Column("time_s"), c_x = t.Column("position_m");
  const int c_tr = t.Column("traction"), c_db = t.Column("dynamic_brake");
  const int c_br = t.Column("brake_reduction_kPa"), c_em = t.Column("emergency"),
            c_ind = t.Column("independent_brake");
  if ((c_t < 0) == (c_x < 0)) Fail(path, 0, "needs exactly one of the columns time_s, position_m");
  for (const std::string& n : t.names)
    if (n != "time_s" && n != "position_m" && n != "traction" && n != "dynamic_brake" &&
        n != "brake_reduction_kPa" && n != "emergency" && n != "independent_brake")
      Fail(path, 0, "unknown column '" + n +
                        "' (allowed: time_s or position_m, traction, dynamic_brake, brake_reduction_kPa, "
                        "emergency, independent_brake)");
  if (t.rows() == 0) Fail(path, 0, "schedule has no rows");
  const int c_key = c_t >= 0 ? c_t : c_x;
  std::vector<double> keys;
  std::vector<Controls> vals;
  for (std::size_t r = 0; r < t.rows(); ++r) {
    const int ln = t.line[r];
    const double k = t.columns[c_key][r];
    if (std::isnan(k)) Fail(path, ln, t.names[c_key] + " is empty");
    if (!keys.empty() && !(k > keys.back()))
      Fail(path, ln, t.names[c_key] + " does not increase; keys must increase strictly");
    Controls c;
    c.traction = c_tr >= 0 && !std::isnan(t.columns[c_tr][r]) ? t.columns[c_tr][r] : 0.0;
    c.dynamic_brake = c_db >= 0 && !std::isnan(t.columns[c_db][r]) ? t.columns[c_db][r] : 0.0;
    if (!(c.traction >= 0.0 && c.traction <= 1.0))
      Fail(path, ln, "traction " + std::to_string(c.traction) + " (allowed: [0, 1])");
    if (!(c.dynamic_brake >= 0.0 && c.dynamic_brake <= 1.0))
      Fail(path, ln, "dynamic_brake " + std::to_string(c.dynamic_brake) + " (allowed: [0, 1])");
    if (c.traction > 0.0 && c.dynamic_brake > 0.0)
      Fail(path, ln, "traction and dynamic_brake both > 0 (one handle: use one at a time)");
    auto cell = [&](int col) { return col >= 0 && !std::isnan(t.columns[col][r]) ? t.columns[col][r] : 0.0; };
    const double red = cell(c_br);
    if (!(red >= 0.0)) Fail(path, ln, "brake_reduction_kPa " + std::to_string(red) + " (allowed: >= 0; 0 = release)");
    c.brake.reduction_Pa = units::KnToN(red);
    const double em = cell(c_em);
    if (em != 0.0 && em != 1.0) Fail(path, ln, "emergency " + std::to_string(em) + " (allowed: 0 or 1)");
    c.brake.emergency = em == 1.0;
    c.brake.independent = cell(c_ind);
    if (!(c.brake.independent >= 0.0 && c.brake.independent <= 1.0))
      Fail(path, ln, "independent_brake " + std::to_string(c.brake.independent) + " (allowed: [0, 1])");
    keys.push_back(k);
    vals.push_back(c);
    if (lines) lines->push_back(ln);
  }
  return ControlSchedule(c_t >= 0 ? ScheduleAxis::kTime : ScheduleAxis::kPosition, std::move(keys),
                         std::move(vals));
}

void WriteTextFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".partial";
  {
    std::ofstream out(tmp);
    if (!out) Fail(path, 0, "cannot write file");
    out << text;
    out.flush();
    if (!out) {
      const int e = errno;
      out.close();
      std::remove(tmp.c_str());
      Fail(path, 0, std::string("write failed (") + std::strerror(e) + ")");
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    Fail(path, 0, "cannot move the finished file into place");
  }
}

void WriteScheduleCsv(const std::string& path, const ControlRecord& record, const std::string& recorded_by) {
  std::string text = "# controls recorded by " + recorded_by + "; replay with driving.mode = \"schedule\"\n" +
                     "time_s,traction,dynamic_brake,brake_reduction_kPa,emergency,independent_brake\n";
  char buf[256];
  for (std::size_t i = 0; i < record.time_s.size(); ++i) {
    const Controls& c = record.controls[i];
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%d,%.17g\n", record.time_s[i], c.traction,
                  c.dynamic_brake, units::NToKn(c.brake.reduction_Pa), c.brake.emergency ? 1 : 0,
                  c.brake.independent);
    text += buf;
  }
  WriteTextFile(path, text);
}

}  // namespace haulsim::io
