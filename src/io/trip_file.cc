#include "io/trip_file.h"

#include <hdf5.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <limits>
#include <ctime>
#include <stdexcept>
#include <utility>
#include <vector>

#include "io/hdf5_file.h"
#include "engine/forces.h"
#include "io/outputs.h"

namespace haulsim::io {

namespace {

// closes an hid_t with the given H5*close function
class Guard {
 public:
  Guard(hid_t id, herr_t (*closer)(hid_t)) : id_(id), closer_(closer) {}
  ~Guard() {
    if (id_ >= 0) closer_(id_);
  }
  Guard(const Guard&) = delete;
  Guard& operator=(const Guard&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, -1); }

 private:
  hid_t id_;
  herr_t (*closer_)(hid_t);
};

// an extendible 1-D double dataset, chunked and deflate-compressed, written a chunk
// at a time (the 1-D counterpart of RowAppender)
class SeriesAppender {
 public:
  SeriesAppender(H5File& file, std::string path, const std::string& units)
      : file_path_(file.path()), path_(std::move(path)) {
    const hsize_t dims = 0, maxdims = H5S_UNLIMITED, chunk = kChunk;
    Guard space(H5Screate_simple(1, &dims, &maxdims), H5Sclose);
    Guard dcpl(H5Pcreate(H5P_DATASET_CREATE), H5Pclose);
    Guard lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
    if (!space.ok() || !dcpl.ok() || !lcpl.ok() || H5Pset_chunk(dcpl.get(), 1, &chunk) < 0 ||
        H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
      Fail("cannot set up dataset creation");
    if (!SetHistoryFilters(dcpl.get())) Fail("cannot set the compression filters");
    Guard dset(H5Dcreate2(file.id(), path_.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), dcpl.get(),
                          H5P_DEFAULT),
               H5Dclose);
    if (!dset.ok()) Fail("cannot create dataset");
    file.SetAttr(path_, "units", units);
    buffer_.reserve(kChunk);
    dset_ = dset.release();
  }
  ~SeriesAppender() {
    try {
      Flush();
    } catch (const Hdf5Error&) {
      // a destructor cannot report; Commit flushes explicitly before closing
    }
    if (dset_ >= 0) H5Dclose(dset_);
  }
  SeriesAppender(const SeriesAppender&) = delete;
  SeriesAppender& operator=(const SeriesAppender&) = delete;

  void Append(double value) {
    buffer_.push_back(value);
    ++rows_;
    if (buffer_.size() >= kChunk) Flush();
  }
  std::size_t rows() const { return rows_; }

  // writes the buffered values (throws Hdf5Error)
  void Flush() {
    if (buffer_.empty()) return;
    const hsize_t start = rows_ - buffer_.size(), count = buffer_.size(), total = rows_;
    if (H5Dset_extent(dset_, &total) < 0) Fail("cannot extend dataset");
    Guard file_space(H5Dget_space(dset_), H5Sclose);
    Guard mem_space(H5Screate_simple(1, &count, nullptr), H5Sclose);
    if (!file_space.ok() || !mem_space.ok() ||
        H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr) < 0 ||
        H5Dwrite(dset_, H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, buffer_.data()) < 0) {
      H5Dset_extent(dset_, &start);  // back to the values really written
      Fail("cannot write values");
    }
    buffer_.clear();
  }

 private:
  static constexpr std::size_t kChunk = 16384;  // 128 KiB of doubles

  [[noreturn]] void Fail(const std::string& what) const {
    H5Eclear2(H5E_DEFAULT);
    throw Hdf5Error("HDF5 file '" + file_path_ + "', object '" + path_ + "': " + what);
  }

  std::string file_path_, path_;
  hid_t dset_ = -1;
  std::size_t rows_ = 0;
  std::vector<double> buffer_;
};


// 2-D histories, checked for their row count on Commit
// the terms of /history/energy, named as in /energy
constexpr const char* kEnergyTerms[] = {"traction",      "dynamic_brake",  "propulsion_resistance",
                                        "curving_resistance", "air_brake", "gravitational",
                                        "kinetic",       "draft_gear",     "draft_gear_stored"};

constexpr const char* kHistory2D[] = {"/history/position",      "/history/velocity",
                                      "/history/acceleration",  "/history/brake_cylinder_pressure",
                                      "/history/coupler_force", "/history/coupler_deflection"};

}  // namespace

struct TripFileWriter::Impl {
  std::string path, partial;
  std::size_t n = 0, nc = 0;
  bool created = false, committed = false;
  std::unique_ptr<H5File> file;
  H5File* ext = nullptr;   // group mode: the trip layout inside another file
  std::string prefix;      // group mode: e.g. "/histories/run_3"
  std::string P(const std::string& p) const {
    if (prefix.empty()) return p;
    return p == "/" ? prefix : prefix + p;
  }
  H5File* open() const { return ext ? ext : file.get(); }
  // 1-D histories
  std::unique_ptr<SeriesAppender> time, traction, dynamic_brake, speed_limit, lead_front, target, steps;
  // the energy ledger so far, Eqs. (7)-(9), one series per term (kEnergyTerms)
  std::vector<std::unique_ptr<SeriesAppender>> energy;
  bool have_energy0 = false;
  double KE0 = 0.0, PE0 = 0.0, U0 = 0.0;
  // per locomotive: traction and dynamic-brake force (absent without locomotives)
  std::unique_ptr<RowAppender> loco_traction, loco_dynamic_brake;
  std::vector<double> loco_row;
  // 2-D histories, in the order of kHistory2D
  std::unique_ptr<RowAppender> position, velocity, acceleration, brake_pressure, coupler_force, deflection;

  ~Impl() { Discard(); }

  void CloseHistories() {
    time.reset();
    traction.reset();
    dynamic_brake.reset();
    speed_limit.reset();
    lead_front.reset();
    target.reset();
    steps.reset();
    position.reset();
    velocity.reset();
    acceleration.reset();
    brake_pressure.reset();
    coupler_force.reset();
    deflection.reset();
    energy.clear();
    loco_traction.reset();
    loco_dynamic_brake.reset();
  }

  // closes everything and removes the partial file unless it was renamed into place
  void Discard() {
    CloseHistories();
    file.reset();
    if (created && !committed) std::remove(partial.c_str());
    created = false;
  }
};

TripFileWriter::TripFileWriter(const std::string& path, const TrainModel& m, const TripFileInputs& inputs)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = path;
  w.partial = path + ".partial";
  w.n = m.n_vehicles();
  w.nc = m.n_connections();
  try {
    w.file = std::make_unique<H5File>(w.partial, H5File::Mode::kCreate);
  } catch (const Hdf5Error& e) {
    throw Hdf5Error("cannot create the trip file for '" + path + "': " + e.what());
  }
  w.created = true;
  // from here on a throw destroys impl_, whose destructor removes the partial file
  Init(m, inputs);
}

TripFileWriter::TripFileWriter(H5File& file, const std::string& group, const TrainModel& m,
                               const TripFileInputs& inputs)
    : impl_(std::make_unique<Impl>()) {
  Impl& w = *impl_;
  w.path = file.path() + ":" + group;
  w.ext = &file;
  w.prefix = group;
  w.n = m.n_vehicles();
  w.nc = m.n_connections();
  Init(m, inputs);
}

void TripFileWriter::Init(const TrainModel& m, const TripFileInputs& inputs) {
  Impl& w = *impl_;
  H5File& f = *w.open();

  // the consist
  std::vector<std::string> type_names;
  std::vector<std::int64_t> is_loco;
  for (std::size_t i = 0; i < w.n; ++i) {
    type_names.push_back(m.types.at(m.type_index.at(i)).name);
    is_loco.push_back(m.loco_index.at(i) >= 0 ? 1 : 0);
  }
  f.WriteVector(w.P("/train/mass"), m.mass_kg, "kg");
  f.WriteVector(w.P("/train/length"), m.length_m, "m");
  f.WriteStrings(w.P("/train/vehicle_type"), type_names, "1");
  f.WriteVectorInt(w.P("/train/is_locomotive"), is_loco, "1");

  // provenance
  f.SetAttr(w.P("/"), "haulsim_version", HAULSIM_VERSION);
  f.SetAttr(w.P("/"), "created_utc", UtcNowIso());
  f.SetAttr(w.P("/"), "scenario_toml", inputs.scenario_toml);
  f.SetAttr(w.P("/"), "scenario_resolved_toml", inputs.resolved_scenario_toml);
  f.SetAttr(w.P("/"), "scenario_path", inputs.scenario_path);


  // the route, as read (the figures of the trip need it)
  {
    std::vector<double> pos, elev, radius, limit;
    for (const RoutePoint& p : m.route.points()) {
      pos.push_back(p.position_m);
      elev.push_back(p.elevation_m);
      radius.push_back(p.curve_radius_m);
      limit.push_back(p.speed_limit_mps);
    }
    f.WriteVector(w.P("/route/position"), pos, "m");
    f.WriteVector(w.P("/route/elevation"), elev, "m");
    f.WriteVector(w.P("/route/curve_radius"), radius, "m");
    f.WriteVector(w.P("/route/speed_limit"), limit, "m/s");
  }

  // the locomotives and their full-handle curves (Fig. 9 of [Wu2014])
  const std::size_t nl = m.locos.size();
  if (nl > 0) {
    std::vector<std::int64_t> vehicle;
    for (std::size_t j = 0; j < nl; ++j) vehicle.push_back(static_cast<std::int64_t>(m.loco_vehicle[j]));
    f.WriteVectorInt(w.P("/locomotives/vehicle"), vehicle, "1");
    std::vector<double> speed;
    for (int k = 0; k <= 130; ++k) speed.push_back(k / 3.6);  // 0 to 130 km/h
    std::vector<double> tr(nl * speed.size()), db(nl * speed.size());
    for (std::size_t j = 0; j < nl; ++j) {
      const double mass = m.mass_kg[m.loco_vehicle[j]];
      for (std::size_t k = 0; k < speed.size(); ++k) {
        tr[j * speed.size() + k] = TractiveForce(m.locos[j], mass, 1.0, speed[k]);
        db[j * speed.size() + k] = DynamicBrakeForce(m.locos[j], mass, 1.0, speed[k]);
      }
    }
    f.WriteVector(w.P("/locomotives/curve_speed"), speed, "m/s");
    f.WriteMatrix(w.P("/locomotives/traction_curve"), nl, speed.size(), tr, "N");
    f.WriteMatrix(w.P("/locomotives/dynamic_brake_curve"), nl, speed.size(), db, "N");
  }

  // histories
  w.time = std::make_unique<SeriesAppender>(f, w.P("/history/time"), "s");
  w.position = std::make_unique<RowAppender>(f, w.P(kHistory2D[0]), w.n, "m");
  w.velocity = std::make_unique<RowAppender>(f, w.P(kHistory2D[1]), w.n, "m/s");
  w.acceleration = std::make_unique<RowAppender>(f, w.P(kHistory2D[2]), w.n, "m/s^2");
  w.brake_pressure = std::make_unique<RowAppender>(f, w.P(kHistory2D[3]), w.n, "Pa");
  w.coupler_force = std::make_unique<RowAppender>(f, w.P(kHistory2D[4]), w.nc, "N");
  w.deflection = std::make_unique<RowAppender>(f, w.P(kHistory2D[5]), w.nc, "m");
  w.traction = std::make_unique<SeriesAppender>(f, w.P("/history/traction_handle"), "1");
  w.dynamic_brake = std::make_unique<SeriesAppender>(f, w.P("/history/dynamic_brake_handle"), "1");
  w.speed_limit = std::make_unique<SeriesAppender>(f, w.P("/history/speed_limit"), "m/s");
  w.lead_front = std::make_unique<SeriesAppender>(f, w.P("/history/lead_front_position"), "m");
  w.target = std::make_unique<SeriesAppender>(f, w.P("/history/target_speed"), "m/s");
  w.steps = std::make_unique<SeriesAppender>(f, w.P("/history/solver_steps"), "1");
  for (const char* term : kEnergyTerms)
    w.energy.push_back(std::make_unique<SeriesAppender>(f, w.P(std::string("/history/energy/") + term), "J"));
  if (nl > 0) {
    w.loco_traction = std::make_unique<RowAppender>(f, w.P("/history/locomotive_traction_force"), nl, "N");
    w.loco_dynamic_brake = std::make_unique<RowAppender>(f, w.P("/history/locomotive_dynamic_brake_force"), nl, "N");
    w.loco_row.resize(nl);
  }
}

TripFileWriter::~TripFileWriter() = default;

void TripFileWriter::OnSample(const TrainModel& m, const TrainState& s, const Workspace& ws) {
  Impl& w = *impl_;
  if (!w.open()) throw std::logic_error("TripFileWriter::OnSample after Commit or Abandon");
  if (s.x.size() != w.n || s.v.size() != w.n || ws.accel_mps2.size() != w.n || ws.coupler_N.size() != w.nc ||
      ws.delta_m.size() != w.nc)
    throw std::invalid_argument("TripFileWriter::OnSample: state does not match the train of the file");
  w.time->Append(s.t_s);
  w.position->Append(s.x.data());
  w.velocity->Append(s.v.data());
  w.acceleration->Append(ws.accel_mps2.data());
  w.brake_pressure->Append(ws.brake_pressure_Pa.data());
  w.coupler_force->Append(ws.coupler_N.data());
  w.deflection->Append(ws.delta_m.data());
  w.traction->Append(s.controls.traction);
  w.dynamic_brake->Append(s.controls.dynamic_brake);
  w.speed_limit->Append(m.route.SpeedLimit(s.x[0]));
  w.lead_front->Append(s.x[0] + 0.5 * m.length_m[0]);
  // the automatic driver's target (NaN in the other modes, and before its first update)
  w.target->Append(m.driving.mode == DrivingMode::kAuto && !s.driver.plan.v_mps.empty()
                       ? s.driver.target_mps
                       : std::numeric_limits<double>::quiet_NaN());
  // accepted solver steps so far: their differences show where the steps went
  w.steps->Append(static_cast<double>(s.step));
  // the ledger so far: work integrals, and the changes since the first sample (the
  // start of the trip) of the kinetic, potential and stored gear energy
  const double KE = KineticEnergy(m, s.v), PE = PotentialEnergy(m, s.x), U = StoredGearEnergy(m, s.x);
  if (!w.have_energy0) {
    w.KE0 = KE;
    w.PE0 = PE;
    w.U0 = U;
    w.have_energy0 = true;
  }
  const WorkIntegrals& wi = s.work;
  const double terms[] = {wi.traction,      wi.dynamic_brake, wi.propulsion, wi.curving,  wi.air_brake,
                          PE - w.PE0,        KE - w.KE0,       wi.gear - (U - w.U0),        U - w.U0};
  static_assert(std::size(terms) == std::size(kEnergyTerms));
  for (std::size_t k = 0; k < w.energy.size(); ++k) w.energy[k]->Append(terms[k]);
  if (w.loco_traction) {
    for (std::size_t j = 0; j < m.locos.size(); ++j) {
      const std::size_t i = m.loco_vehicle[j];
      w.loco_row[j] = TractiveForce(m.locos[j], m.mass_kg[i], s.controls.traction, s.v[i]);
    }
    w.loco_traction->Append(w.loco_row.data());
    for (std::size_t j = 0; j < m.locos.size(); ++j) {
      const std::size_t i = m.loco_vehicle[j];
      w.loco_row[j] = DynamicBrakeForce(m.locos[j], m.mass_kg[i], s.controls.dynamic_brake, s.v[i]);
    }
    w.loco_dynamic_brake->Append(w.loco_row.data());
  }
}

void TripFileWriter::Commit(const TrainModel& m, const TripResult& r) {
  Impl& w = *impl_;
  if (!w.open()) throw std::logic_error("TripFileWriter::Commit after Commit or Abandon");
  H5File& f = *w.open();

  // /summary and /energy: every scalar of the catalogue (io/outputs.h)
  for (const OutputSpec& o : TripScalars()) {
    const double v = o.value(r);
    if (o.integer)
      f.WriteScalarInt(w.P(o.h5_path), static_cast<std::int64_t>(v), o.units);
    else
      f.WriteScalar(w.P(o.h5_path), v, o.units);
  }

  // air brake: signal sources, and each vehicle's delay and charging rate at the
  // last command (Eqs. (3) and (5))
  {
    std::vector<std::int64_t> src;
    std::vector<double> src_delay, delay, beta;
    std::vector<std::int64_t> k;
    for (const BrakeSource& b : m.air_brake.sources) {
      src.push_back(b.vehicle);
      src_delay.push_back(b.delay_s);
    }
    for (const CylinderState& c : r.final_brake.cylinders) {
      delay.push_back(c.delay_s);
      beta.push_back(c.beta);
      k.push_back(c.k);
    }
    f.WriteVectorInt(w.P("/air_brake/source_vehicle"), src, "1");
    f.WriteVector(w.P("/air_brake/source_delay"), src_delay, "s");
    f.WriteVector(w.P("/air_brake/delay"), delay, "s");
    f.WriteVector(w.P("/air_brake/charging_rate"), beta, "1/s");
    f.WriteVectorInt(w.P("/air_brake/nearest_source_interval"), k, "1");
    f.WriteVector(w.P("/air_brake/pipe_position"), m.brake_position_m, "m");
  }
  f.SetAttr(w.P("/"), "trip_status", TripStatusName(r.status));
  f.SetAttr(w.P("/"), "trip_message", r.message);

  // envelopes
  const Envelopes& env = r.envelopes;
  f.WriteVector(w.P("/envelopes/connection_max_force"), env.max_force_N, "N");
  f.WriteVector(w.P("/envelopes/connection_min_force"), env.min_force_N, "N");
  f.WriteVector(w.P("/envelopes/connection_max_deflection"), env.max_deflection_m, "m");
  f.WriteVector(w.P("/envelopes/connection_min_deflection"), env.min_deflection_m, "m");
  f.WriteVector(w.P("/envelopes/vehicle_max_abs_acceleration"), env.max_abs_acceleration_mps2, "m/s^2");

  // controls as applied
  std::vector<double> traction, dynamic_brake, reduction, independent;
  std::vector<std::int64_t> emergency;
  for (const Controls& c : r.controls.controls) {
    traction.push_back(c.traction);
    dynamic_brake.push_back(c.dynamic_brake);
    reduction.push_back(c.brake.reduction_Pa);
    emergency.push_back(c.brake.emergency ? 1 : 0);
    independent.push_back(c.brake.independent);
  }
  f.WriteVector(w.P("/controls/time"), r.controls.time_s, "s");
  f.WriteVector(w.P("/controls/traction"), traction, "1");
  f.WriteVector(w.P("/controls/dynamic_brake"), dynamic_brake, "1");
  f.WriteVector(w.P("/controls/brake_reduction"), reduction, "Pa");
  f.WriteVectorInt(w.P("/controls/emergency"), emergency, "1");
  f.WriteVector(w.P("/controls/independent_brake"), independent, "1");

  // histories: flush what is buffered, then check nothing was lost on close
  // (RowAppender flushes in its destructor, which cannot report)
  const std::size_t rows = w.time->rows();
  for (SeriesAppender* a : {w.time.get(), w.traction.get(), w.dynamic_brake.get(), w.speed_limit.get(),
                            w.lead_front.get(), w.target.get(), w.steps.get()})
    a->Flush();
  for (auto& a : w.energy) a->Flush();
  w.CloseHistories();
  for (const char* p : kHistory2D) {
    const std::vector<std::uint64_t> shape = f.Shape(w.P(p));
    if (shape.empty() || shape[0] != rows)
      throw Hdf5Error("HDF5 file '" + w.partial + "', object '" + p + "': expected " + std::to_string(rows) +
                      " rows, found " + (shape.empty() ? std::string("none") : std::to_string(shape[0])));
  }
  f.Flush();
  if (w.ext) {  // group mode: the enclosing file stays open and in place
    w.ext = nullptr;
    w.committed = true;
    return;
  }
  w.file->Close();  // throws if the last writes failed; the destructor then removes the partial file
  w.file.reset();

  // into place (this replaces a previous file only now)
  if (std::rename(w.partial.c_str(), w.path.c_str()) != 0)
    throw Hdf5Error("cannot rename '" + w.partial + "' to '" + w.path + "': " + std::strerror(errno));
  w.committed = true;
}

void TripFileWriter::Abandon() { impl_->Discard(); }

}  // namespace haulsim::io
