// The parameter table: every tunable number of a scenario, bound once.
//
// Each binding names one value by its dotted path in a scenario file
// (`draft_gears.MT2.draft.preload_kN`), gives its unit in the file and the
// conversion to SI, its allowed range and default, the scopes it can be set at, a
// one-line description, and how it is set on and read from a TrainModel. The
// scenario reader, `--set`, sweep parameters (whole-train and per element) and
// calibration parameter blocks all go through this table; nothing else holds a
// range or a unit conversion for these values. `haulsim params` prints it and
// docs/parameters.md is generated from it.
//
// The table lives in io, not in the engine, because its paths are file keys: the
// engine speaks only in model terms (TrainModel fields, "vehicle 17", "connection 3").
#pragma once

#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "engine/train_model.h"

namespace haulsim::io {

// What a binding's value belongs to: the whole train, a vehicle (its type record
// and per-vehicle copies) or a connection (its draft-gear record and copies).
enum class Owner { kTrain, kVehicle, kConnection };

// Scopes a value can be set at (bit flags).
enum Scope : unsigned {
  kScopeTrain = 1,       // one value for the whole train (train-level sections)
  kScopeType = 2,        // one value per vehicle type or draft gear of the library
  kScopeConnection = 4,  // a value per connection (sweeps: per = "connection")
  kScopeVehicle = 8,     // a value per vehicle (sweeps: per = "vehicle")
};

// file value -> SI: v * mul / div (the same arithmetic as engine/units.h)
struct Conversion {
  double mul = 1.0, div = 1.0;
  double ToSi(double v) const { return v * mul / div; }
  double FromSi(double si) const { return si * div / mul; }
};

struct Binding {
  std::string section;   // "vehicle_types", "draft_gears", "air_brake", "initial", "driving.auto", "solver"
  std::string key;       // below the section (and the element name): "mass_t", "draft.preload_kN"
  std::string unit;      // in the file ("" for a plain number)
  std::string si_unit;   // of the model value
  Conversion conversion;
  Owner owner = Owner::kTrain;
  unsigned scopes = kScopeTrain;
  double lo = 0.0, hi = 0.0;  // allowed range, in file units
  bool lo_open = false, hi_open = false;
  bool integer = false;
  std::optional<double> default_value;       // in file units; none: required
  std::optional<double> default_locomotive;  // a different default for locomotive types
  std::string default_text;                  // when the default is computed (shown instead)
  bool locomotive_only = false;              // vehicle types of kind "locomotive" only
  bool wedge_spring_only = false;            // wedge-spring draft gears only
  std::string rule;                          // how it is tied to other values ("" if not)
  std::string description;
  // exactly one pair is set, by owner; values in SI
  std::function<void(TrainModel&, double)> set_train;
  std::function<double(const TrainModel&)> get_train;
  std::function<void(VehicleType&, double)> set_vehicle;
  std::function<double(const VehicleType&)> get_vehicle;
  std::function<void(DraftGearParams&, double)> set_gear;
  std::function<double(const DraftGearParams&)> get_gear;

  // "draft_gears.<gear>.draft.preload_kN"
  std::string Pattern() const;
  // "[0, 200] mm", "(0, 1000] t"
  std::string RangeText() const;
  bool InRange(double file_value) const;
  std::string ScopesText() const;
  std::string DefaultText() const;
};

// Every binding, in document order.
const std::vector<Binding>& ParameterTable();
// Bindings of one section whose key starts with `prefix` and has no further dot
// after it (e.g. section "vehicle_types", prefix "brake.").
std::vector<const Binding*> BindingsAt(const std::string& section, const std::string& prefix);

// A path resolved against a model: the binding and the library element it names.
struct ParameterRef {
  const Binding* binding = nullptr;
  std::string path;      // as given
  std::string element;   // the vehicle type or draft gear ("" for train values)
  int index = -1;        // its index in TrainModel::types or ::gears (-1 for train values)
};

// Resolves a dotted path against a model (its vehicle types and draft gears).
// Throws InputError naming the path and what is allowed (the known sections,
// elements and keys).
ParameterRef ResolveParameter(const TrainModel& m, const std::string& path);

// The elements a per-element value of `p` is drawn for: the connections that use the
// gear, or the vehicles of the type, in train order.
std::vector<std::size_t> ParameterElements(const TrainModel& m, const ParameterRef& p);

// Sets a value given in file units: the whole train, or (a type-scoped path) the
// library record and every vehicle or connection of it. Checks the range; throws
// InputError naming the path, the value and the allowed range. Vehicle values take
// effect in the derived arrays after FinishParameters.
void SetParameter(TrainModel& m, const ParameterRef& p, double file_value);
// Sets the value of one element only (a vehicle or connection index).
void SetElementParameter(TrainModel& m, const ParameterRef& p, std::size_t element, double file_value);
// The value in file units: of the library record (or train), or of one element.
double GetParameter(const TrainModel& m, const ParameterRef& p);
double GetElementParameter(const TrainModel& m, const ParameterRef& p, std::size_t element);
// Recomputes what follows from the records (the derived arrays).
void FinishParameters(TrainModel& m);

// A broken rule: the path of the value to change, its value and what the rule says.
struct RuleViolation {
  std::string path;     // e.g. "draft_gears.MT2.draft.mu_static"
  std::string element;  // "" (library or train), or "connection 3" / "vehicle 17"
  std::string message;  // e.g. "= 0.6 is not allowed: must be < tan(wedge_angle_deg) = 0.577"
};
// Checks every rule that ties values together, on the library records and the train
// values and (with `elements`) on every vehicle and connection. Empty if all hold.
std::vector<RuleViolation> CheckRules(const TrainModel& m, bool elements);

// The table as text: one binding per line (path, unit, default, range, scopes,
// description), those whose pattern starts with `prefix`; and as Markdown.
std::string FormatParameterTable(const std::string& prefix);
std::string ParameterTableMarkdown();

}  // namespace haulsim::io
