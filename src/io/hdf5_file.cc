#include <ctime>
#include "io/hdf5_file.h"

#include <hdf5.h>

#include <algorithm>
#include <cstring>
#include <type_traits>
#include <utility>

namespace haulsim::io {

std::string UtcNow(const char* format) {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[64];
  return std::strftime(buf, sizeof buf, format, &tm) > 0 ? std::string(buf) : std::string();
}

std::string UtcNowIso() { return UtcNow("%Y-%m-%dT%H:%M:%SZ"); }


static_assert(std::is_same_v<hid_t, std::int64_t>, "hid_t is stored as std::int64_t");

namespace {

// an hid_t closed by its matching H5*close function
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  ~Handle() { Reset(); }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), closer_(o.closer_) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      Reset();
      id_ = std::exchange(o.id_, -1);
      closer_ = o.closer_;
    }
    return *this;
  }
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  hid_t release() { return std::exchange(id_, -1); }
  void Reset() {
    if (id_ >= 0 && closer_) closer_(id_);
    id_ = -1;
  }

 private:
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

Handle Space(hid_t id) { return Handle(id, H5Sclose); }
Handle Type(hid_t id) { return Handle(id, H5Tclose); }
Handle Plist(hid_t id) { return Handle(id, H5Pclose); }
Handle Dataset(hid_t id) { return Handle(id, H5Dclose); }
Handle Attribute(hid_t id) { return Handle(id, H5Aclose); }
Handle Object(hid_t id) { return Handle(id, H5Oclose); }

// hdf5 prints its error stack to stderr by default; errors become exceptions here.
// (the setting is per thread in thread-safe builds, so it is applied on every open)
void SilenceHdf5Errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

// the innermost message of the current error stack (where the error was detected)
herr_t FirstDescription(unsigned n, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n == 0 && err && err->desc) *out = err->desc;
  return 0;
}

std::string StackDetail() {
  std::string detail;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, FirstDescription, &detail);
  H5Eclear2(H5E_DEFAULT);
  // a failed system call: "file write failed: time = ..., errno = 28, error message =
  // 'No space left on device', buf = 0x..., ..." -> "file write failed: No space left on device"
  const std::string key = "error message = '";
  if (const auto m = detail.find(key); m != std::string::npos) {
    const auto end = detail.find('\'', m + key.size());
    const auto colon = detail.find(':');
    if (end != std::string::npos && colon != std::string::npos && colon < m)
      detail = detail.substr(0, colon) + ": " + detail.substr(m + key.size(), end - m - key.size());
  }
  return detail;
}

[[noreturn]] void Fail(const std::string& file, const std::string& object, const std::string& what) {
  const std::string detail = StackDetail();
  std::string msg = "HDF5 file '" + file + "', object '" + object + "': " + what;
  if (!detail.empty()) msg += " (" + detail + ")";
  throw Hdf5Error(msg);
}

// file and object names of an open id, for errors raised where only the id is known
std::string FileName(hid_t id) {
  const ssize_t n = H5Fget_name(id, nullptr, 0);
  if (n <= 0) return "?";
  std::string s(static_cast<std::size_t>(n) + 1, '\0');
  H5Fget_name(id, s.data(), s.size());
  s.resize(static_cast<std::size_t>(n));
  return s;
}

std::string ObjectName(hid_t id) {
  const ssize_t n = H5Iget_name(id, nullptr, 0);
  if (n <= 0) return "?";
  std::string s(static_cast<std::size_t>(n) + 1, '\0');
  H5Iget_name(id, s.data(), s.size());
  s.resize(static_cast<std::size_t>(n));
  return s;
}

[[noreturn]] void FailId(hid_t id, const std::string& what) {
  const std::string detail = StackDetail();
  std::string msg = "HDF5 file '" + FileName(id) + "', object '" + ObjectName(id) + "': " + what;
  if (!detail.empty()) msg += " (" + detail + ")";
  H5Eclear2(H5E_DEFAULT);
  throw Hdf5Error(msg);
}

// variable-length UTF-8 string type
Handle VlenStringType() {
  Handle t = Type(H5Tcopy(H5T_C_S1));
  if (!t.ok() || H5Tset_size(t.get(), H5T_VARIABLE) < 0 || H5Tset_cset(t.get(), H5T_CSET_UTF8) < 0)
    return Handle();
  return t;
}

// writes (or replaces) a scalar attribute; returns false on failure (stack left for Fail)
bool WriteAttr(hid_t obj, const std::string& name, hid_t type, const void* value) {
  const htri_t exists = H5Aexists(obj, name.c_str());
  if (exists < 0) return false;
  if (exists > 0 && H5Adelete(obj, name.c_str()) < 0) return false;
  Handle space = Space(H5Screate(H5S_SCALAR));
  if (!space.ok()) return false;
  Handle attr = Attribute(H5Acreate2(obj, name.c_str(), type, space.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!attr.ok()) return false;
  return H5Awrite(attr.get(), type, value) >= 0;
}

bool WriteStringAttr(hid_t obj, const std::string& name, const std::string& value) {
  Handle type = VlenStringType();
  if (!type.ok()) return false;
  const char* p = value.c_str();
  return WriteAttr(obj, name, type.get(), &p);
}

// path components, empty ones dropped ("/a//b/" -> {a, b})
std::vector<std::string> Components(const std::string& path) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < path.size()) {
    const std::size_t j = std::min(path.find('/', i), path.size());
    if (j > i) out.push_back(path.substr(i, j - i));
    i = j + 1;
  }
  return out;
}

bool DeflateAvailable() {
  static const bool ok = [] {
    if (H5Zfilter_avail(H5Z_FILTER_DEFLATE) <= 0) return false;
    unsigned info = 0;
    if (H5Zget_filter_info(H5Z_FILTER_DEFLATE, &info) < 0) return false;
    return (info & H5Z_FILTER_CONFIG_ENCODE_ENABLED) != 0;
  }();
  return ok;
}

// chunk rows so that a chunk holds about 128 KiB (at least one row)
std::size_t ChunkRows(std::size_t columns) {
  constexpr std::size_t kTargetBytes = 128 * 1024;
  const std::size_t row_bytes = std::max<std::size_t>(columns, 1) * sizeof(double);
  return std::max<std::size_t>(1, kTargetBytes / row_bytes);
}

}  // namespace

bool SetHistoryFilters(std::int64_t dcpl) {
  if (!DeflateAvailable()) return true;  // stored plain, still readable everywhere
  return H5Pset_shuffle(dcpl) >= 0 && H5Pset_deflate(dcpl, 1) >= 0;
}

// ---------------------------------------------------------------------------------------
// H5File

H5File::H5File(const std::string& path, Mode mode) : path_(path) {
  SilenceHdf5Errors();
  hid_t id = -1;
  switch (mode) {
    case Mode::kCreate: id = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT); break;
    case Mode::kRead: id = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); break;
    case Mode::kReadWrite: id = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT); break;
  }
  if (id < 0) Fail(path, "/", mode == Mode::kCreate ? "cannot create file" : "cannot open file");
  id_ = id;
}

H5File::~H5File() {
  if (id_ >= 0) H5Fclose(id_);
}

void H5File::Close() {
  if (id_ < 0) return;
  const hid_t id = id_;
  id_ = -1;
  if (H5Fclose(id) < 0) Fail(path_, "/", "cannot close file (its last writes failed)");
}

bool Hdf5ObjectsLeftOpen() { return H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL) > 0; }

void H5File::Flush() {
  if (H5Fflush(id_, H5F_SCOPE_LOCAL) < 0) Fail(path_, "/", "cannot flush file");
}

namespace {

// creates a dataset (with parent groups) of `rank` 0 or 1, writes it, adds `units`
void WriteDataset(hid_t file, const std::string& file_path, const std::string& path, hid_t file_type,
                  hid_t mem_type, int rank, hsize_t count, const void* data, const std::string& units) {
  if (Components(path).empty()) Fail(file_path, path, "dataset path is empty");
  Handle space = Space(rank == 0 ? H5Screate(H5S_SCALAR) : H5Screate_simple(1, &count, nullptr));
  if (!space.ok()) Fail(file_path, path, "cannot create dataspace");
  Handle lcpl = Plist(H5Pcreate(H5P_LINK_CREATE));
  if (!lcpl.ok() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
    Fail(file_path, path, "cannot create link property list");
  Handle dset = Dataset(
      H5Dcreate2(file, path.c_str(), file_type, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!dset.ok()) Fail(file_path, path, "cannot create dataset");
  const bool empty = rank == 1 && count == 0;
  if (!empty && data && H5Dwrite(dset.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    Fail(file_path, path, "cannot write dataset");
  if (!WriteStringAttr(dset.get(), "units", units)) Fail(file_path, path, "cannot write attribute 'units'");
}

}  // namespace

void H5File::WriteScalar(const std::string& path, double value, const std::string& units) {
  WriteDataset(id_, path_, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 0, 1, &value, units);
}

void H5File::WriteScalarInt(const std::string& path, std::int64_t value, const std::string& units) {
  WriteDataset(id_, path_, path, H5T_STD_I64LE, H5T_NATIVE_INT64, 0, 1, &value, units);
}

void H5File::WriteVector(const std::string& path, const std::vector<double>& v, const std::string& units) {
  WriteDataset(id_, path_, path, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, 1, v.size(), v.data(), units);
}

void H5File::WriteVectorInt(const std::string& path, const std::vector<std::int64_t>& v,
                            const std::string& units) {
  WriteDataset(id_, path_, path, H5T_STD_I64LE, H5T_NATIVE_INT64, 1, v.size(), v.data(), units);
}

void H5File::WriteStrings(const std::string& path, const std::vector<std::string>& v, const std::string& units) {
  Handle type = VlenStringType();
  if (!type.ok()) Fail(path_, path, "cannot create string type");
  std::vector<const char*> ptrs;
  ptrs.reserve(v.size());
  for (const std::string& s : v) ptrs.push_back(s.c_str());
  WriteDataset(id_, path_, path, type.get(), type.get(), 1, ptrs.size(), ptrs.data(), units);
}

void H5File::WriteMatrix(const std::string& path, std::size_t rows, std::size_t cols, const std::vector<double>& v,
                         const std::string& units) {
  if (v.size() != rows * cols) Fail(path_, path, "matrix data does not match its shape");
  hsize_t dims[2] = {rows, cols};
  Handle space = Space(H5Screate_simple(2, dims, nullptr));
  if (!space.ok()) Fail(path_, path, "cannot create dataspace");
  Handle lcpl = Plist(H5Pcreate(H5P_LINK_CREATE));
  if (!lcpl.ok() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
    Fail(path_, path, "cannot create link property list");
  Handle dset = Dataset(H5Dcreate2(id_, path.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), H5P_DEFAULT, H5P_DEFAULT));
  if (!dset.ok()) Fail(path_, path, "cannot create dataset");
  if (!v.empty() && H5Dwrite(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0)
    Fail(path_, path, "cannot write dataset");
  if (!WriteStringAttr(dset.get(), "units", units)) Fail(path_, path, "cannot write attribute 'units'");
}

namespace {
void WriteOne(hid_t file, const std::string& file_path, const std::string& path, std::uint64_t index, hid_t mem_type,
              const void* value) {
  Handle dset = Dataset(H5Dopen2(file, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(file_path, path, "cannot open dataset");
  Handle fspace = Space(H5Dget_space(dset.get()));
  const hsize_t start = index, count = 1;
  if (!fspace.ok() || H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, &start, nullptr, &count, nullptr) < 0)
    Fail(file_path, path, "cannot select element " + std::to_string(index));
  Handle mspace = Space(H5Screate_simple(1, &count, nullptr));
  if (H5Dwrite(dset.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, value) < 0)
    Fail(file_path, path, "cannot write element " + std::to_string(index));
}
}  // namespace

void H5File::WriteElement(const std::string& path, std::uint64_t index, double value) {
  WriteOne(id_, path_, path, index, H5T_NATIVE_DOUBLE, &value);
}
void H5File::WriteElementInt(const std::string& path, std::uint64_t index, std::int64_t value) {
  WriteOne(id_, path_, path, index, H5T_NATIVE_INT64, &value);
}
void H5File::WriteElementString(const std::string& path, std::uint64_t index, const std::string& value) {
  Handle type = VlenStringType();
  const char* p = value.c_str();
  WriteOne(id_, path_, path, index, type.get(), &p);
}

std::vector<std::string> H5File::ReadAttrStrings(const std::string& object, const std::string& name) const {
  std::vector<std::string> out;
  Handle obj = Object(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!obj.ok() || H5Aexists(obj.get(), name.c_str()) <= 0) return out;
  Handle attr = Attribute(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT));
  Handle space = Space(H5Aget_space(attr.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n <= 0) return out;
  Handle type = VlenStringType();
  std::vector<char*> raw(static_cast<std::size_t>(n), nullptr);
  if (H5Aread(attr.get(), type.get(), raw.data()) < 0) Fail(path_, object, "cannot read attribute '" + name + "'");
  for (char* c : raw) out.emplace_back(c ? c : "");
  H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, raw.data());
  return out;
}

namespace {
herr_t CollectName(hid_t, const char* name, const H5L_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> H5File::List(const std::string& group) const {
  std::vector<std::string> out;
  if (!Exists(group)) return out;
  Handle g = Object(H5Oopen(id_, group.c_str(), H5P_DEFAULT));
  if (!g.ok()) return out;
  hsize_t idx = 0;
  H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, CollectName, &out);
  return out;
}

void H5File::Remove(const std::string& path) {
  if (Exists(path) && H5Ldelete(id_, path.c_str(), H5P_DEFAULT) < 0) Fail(path_, path, "cannot remove");
}

void H5File::SetAttrStrings(const std::string& object, const std::string& name,
                            const std::vector<std::string>& values) {
  Handle obj = Object(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!obj.ok()) Fail(path_, object, "cannot open object for attribute '" + name + "'");
  if (H5Aexists(obj.get(), name.c_str()) > 0) H5Adelete(obj.get(), name.c_str());
  Handle type = VlenStringType();
  const hsize_t n = values.size();
  Handle space = Space(H5Screate_simple(1, &n, nullptr));
  Handle attr = Attribute(H5Acreate2(obj.get(), name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  std::vector<const char*> ptrs;
  for (const std::string& s : values) ptrs.push_back(s.c_str());
  if (!attr.ok() || (n > 0 && H5Awrite(attr.get(), type.get(), ptrs.data()) < 0))
    Fail(path_, object, "cannot write attribute '" + name + "'");
}

namespace {
Handle FixedStringType(std::size_t width) {
  Handle t = Type(H5Tcopy(H5T_C_S1));
  if (t.ok()) {
    H5Tset_size(t.get(), width);
    H5Tset_strpad(t.get(), H5T_STR_NULLPAD);
    H5Tset_cset(t.get(), H5T_CSET_UTF8);
  }
  return t;
}
}  // namespace

void H5File::WriteFixedStrings(const std::string& path, const std::vector<std::string>& v, std::size_t width,
                               const std::string& units) {
  Handle type = FixedStringType(width);
  std::vector<char> buf(v.size() * width, '\0');
  for (std::size_t i = 0; i < v.size(); ++i) v[i].copy(&buf[i * width], std::min(width, v[i].size()));
  WriteDataset(id_, path_, path, type.get(), type.get(), 1, v.size(), buf.data(), units);
}

void H5File::CreateFixedStrings(const std::string& path, std::size_t n, std::size_t width, const std::string& units) {
  Handle type = FixedStringType(width);
  WriteDataset(id_, path_, path, type.get(), type.get(), 1, n, nullptr, units);
}

std::vector<std::string> H5File::ReadStringsAt(const std::string& path, const std::vector<std::uint64_t>& indices) const {
  Handle dset = Dataset(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(path_, path, "cannot open dataset");
  Handle space = Space(H5Dget_space(dset.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  std::vector<std::string> out(static_cast<std::size_t>(std::max<hssize_t>(n, 0)));
  Handle ftype = Type(H5Dget_type(dset.get()));
  if (H5Tis_variable_str(ftype.get()) > 0) {  // variable-length strings: read whole
    std::vector<std::string> all = ReadStrings(path);
    for (std::uint64_t i : indices)
      if (i < all.size()) out[i] = all[i];
    return out;
  }
  const std::size_t width = H5Tget_size(ftype.get());
  Handle mem = FixedStringType(width);
  std::vector<char> buf(width + 1, '\0');
  for (std::uint64_t i : indices) {
    if (static_cast<hssize_t>(i) >= n) Fail(path_, path, "index " + std::to_string(i) + " is beyond the dataset");
    const hsize_t start = i, one = 1;
    Handle fs = Space(H5Dget_space(dset.get()));
    Handle ms = Space(H5Screate_simple(1, &one, nullptr));
    if (H5Sselect_hyperslab(fs.get(), H5S_SELECT_SET, &start, nullptr, &one, nullptr) < 0 ||
        H5Dread(dset.get(), mem.get(), ms.get(), fs.get(), H5P_DEFAULT, buf.data()) < 0)
      Fail(path_, path, "cannot read string " + std::to_string(i));
    out[i].assign(buf.data(), strnlen(buf.data(), width));
  }
  return out;
}

void H5File::WriteElementFixedString(const std::string& path, std::uint64_t index, const std::string& value) {
  Handle dset = Dataset(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(path_, path, "cannot open dataset");
  Handle type = Type(H5Dget_type(dset.get()));
  const std::size_t width = H5Tget_size(type.get());
  std::vector<char> buf(width, '\0');
  value.copy(buf.data(), std::min(width, value.size()));
  Handle mem = FixedStringType(width);
  WriteOne(id_, path_, path, index, mem.get(), buf.data());
}

std::vector<std::string> H5File::ReadStrings(const std::string& path) const {
  Handle dset = Dataset(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(path_, path, "cannot open dataset");
  Handle space = Space(H5Dget_space(dset.get()));
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  Handle ftype = Type(H5Dget_type(dset.get()));
  if (H5Tis_variable_str(ftype.get()) <= 0) {
    const std::size_t width = H5Tget_size(ftype.get());
    std::vector<char> buf(static_cast<std::size_t>(std::max<hssize_t>(n, 0)) * width + 1, '\0');
    Handle mem = FixedStringType(width);
    if (n > 0 && H5Dread(dset.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, buf.data()) < 0)
      Fail(path_, path, "cannot read strings");
    std::vector<std::string> out;
    for (hssize_t i = 0; i < n; ++i) {
      const char* p = &buf[static_cast<std::size_t>(i) * width];
      out.emplace_back(p, strnlen(p, width));
    }
    return out;
  }
  std::vector<char*> raw(static_cast<std::size_t>(std::max<hssize_t>(n, 0)), nullptr);
  Handle type = VlenStringType();
  if (n > 0 && H5Dread(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, raw.data()) < 0)
    Fail(path_, path, "cannot read strings");
  std::vector<std::string> out;
  for (char* c : raw) out.emplace_back(c ? c : "");
  if (n > 0) H5Dvlen_reclaim(type.get(), space.get(), H5P_DEFAULT, raw.data());
  return out;
}

void H5File::SetAttr(const std::string& object, const std::string& name, const std::string& value) {
  Handle obj = Object(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!obj.ok()) Fail(path_, object, "cannot open object");
  if (!WriteStringAttr(obj.get(), name, value)) Fail(path_, object, "cannot write attribute '" + name + "'");
}

void H5File::SetAttr(const std::string& object, const std::string& name, double value) {
  Handle obj = Object(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!obj.ok()) Fail(path_, object, "cannot open object");
  Handle type = Type(H5Tcopy(H5T_IEEE_F64LE));
  if (!type.ok() || !WriteAttr(obj.get(), name, type.get(), &value))
    Fail(path_, object, "cannot write attribute '" + name + "'");
}

bool H5File::Exists(const std::string& path) const {
  // check link by link, so a missing intermediate group is "false", not an error
  std::string prefix;
  for (const std::string& c : Components(path)) {
    prefix += "/" + c;
    if (H5Lexists(id_, prefix.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
  }
  if (prefix.empty()) return true;  // the root group
  // the last link must resolve to an object (a dangling soft link does not count)
  const htri_t ok = H5Oexists_by_name(id_, prefix.c_str(), H5P_DEFAULT);
  if (ok < 0) H5Eclear2(H5E_DEFAULT);
  return ok > 0;
}

namespace {

// reads a numeric dataset, all elements, as double
std::vector<double> ReadAll(hid_t file, const std::string& file_path, const std::string& path) {
  Handle dset = Dataset(H5Dopen2(file, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(file_path, path, "cannot open dataset");
  Handle type = Type(H5Dget_type(dset.get()));
  if (!type.ok()) Fail(file_path, path, "cannot get datatype");
  const H5T_class_t cls = H5Tget_class(type.get());
  if (cls != H5T_FLOAT && cls != H5T_INTEGER) Fail(file_path, path, "dataset is not numeric");
  Handle space = Space(H5Dget_space(dset.get()));
  if (!space.ok()) Fail(file_path, path, "cannot get dataspace");
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) Fail(file_path, path, "cannot get dataset size");
  std::vector<double> out(static_cast<std::size_t>(n));
  if (n > 0 && H5Dread(dset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()) < 0)
    Fail(file_path, path, "cannot read dataset");
  return out;
}

}  // namespace

double H5File::ReadScalar(const std::string& path) const {
  const std::vector<double> v = ReadAll(id_, path_, path);
  if (v.size() != 1)
    throw Hdf5Error("HDF5 file '" + path_ + "', object '" + path + "': expected one value, found " +
                    std::to_string(v.size()));
  return v[0];
}

std::vector<double> H5File::ReadVector(const std::string& path) const { return ReadAll(id_, path_, path); }

std::vector<std::uint64_t> H5File::Shape(const std::string& path) const {
  Handle dset = Dataset(H5Dopen2(id_, path.c_str(), H5P_DEFAULT));
  if (!dset.ok()) Fail(path_, path, "cannot open dataset");
  Handle space = Space(H5Dget_space(dset.get()));
  if (!space.ok()) Fail(path_, path, "cannot get dataspace");
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) Fail(path_, path, "cannot get rank");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0)
    Fail(path_, path, "cannot get dimensions");
  return std::vector<std::uint64_t>(dims.begin(), dims.end());
}

std::string H5File::ReadAttrString(const std::string& object, const std::string& name) const {
  const std::string what = "attribute '" + name + "'";
  Handle obj = Object(H5Oopen(id_, object.c_str(), H5P_DEFAULT));
  if (!obj.ok()) Fail(path_, object, "cannot open object");
  Handle attr = Attribute(H5Aopen(obj.get(), name.c_str(), H5P_DEFAULT));
  if (!attr.ok()) Fail(path_, object, "cannot open " + what);
  Handle type = Type(H5Aget_type(attr.get()));
  if (!type.ok()) Fail(path_, object, "cannot get the type of " + what);
  if (H5Tget_class(type.get()) != H5T_STRING) Fail(path_, object, what + " is not a string");
  Handle space = Space(H5Aget_space(attr.get()));
  if (!space.ok() || H5Sget_simple_extent_npoints(space.get()) != 1)
    Fail(path_, object, what + " is not a single string");
  const htri_t vlen = H5Tis_variable_str(type.get());
  if (vlen < 0) Fail(path_, object, "cannot inspect the type of " + what);
  // memory type: same length kind, character set and padding as the stored one
  Handle mem = Type(H5Tcopy(H5T_C_S1));
  if (!mem.ok() || H5Tset_size(mem.get(), vlen > 0 ? H5T_VARIABLE : H5Tget_size(type.get())) < 0 ||
      H5Tset_cset(mem.get(), H5Tget_cset(type.get())) < 0 ||
      H5Tset_strpad(mem.get(), H5Tget_strpad(type.get())) < 0)
    Fail(path_, object, "cannot make a memory type for " + what);
  if (vlen > 0) {
    char* p = nullptr;
    if (H5Aread(attr.get(), mem.get(), &p) < 0) Fail(path_, object, "cannot read " + what);
    std::string s = p ? p : "";
    H5free_memory(p);
    return s;
  }
  // fixed length: may be null-terminated, null- or space-padded
  const std::size_t size = H5Tget_size(type.get());
  std::string s(size, '\0');
  if (size > 0 && H5Aread(attr.get(), mem.get(), s.data()) < 0) Fail(path_, object, "cannot read " + what);
  s.resize(std::strlen(s.c_str()));
  if (H5Tget_strpad(type.get()) == H5T_STR_SPACEPAD) {
    while (!s.empty() && s.back() == ' ') s.pop_back();
  }
  return s;
}

// ---------------------------------------------------------------------------------------
// RowAppender

RowAppender::RowAppender(H5File& file, const std::string& path, std::size_t columns, const std::string& units)
    : cols_(columns), chunk_rows_(ChunkRows(columns)) {
  SilenceHdf5Errors();
  if (Components(path).empty()) Fail(file.path(), path, "dataset path is empty");
  // (0, columns) now, unlimited rows; with 0 columns the column dimension is
  // unlimited too, because a chunk dimension may not exceed a fixed maximum
  const hsize_t dims[2] = {0, static_cast<hsize_t>(columns)};
  const hsize_t maxdims[2] = {H5S_UNLIMITED, columns == 0 ? H5S_UNLIMITED : static_cast<hsize_t>(columns)};
  const hsize_t chunk[2] = {static_cast<hsize_t>(chunk_rows_), std::max<hsize_t>(columns, 1)};
  Handle space = Space(H5Screate_simple(2, dims, maxdims));
  if (!space.ok()) Fail(file.path(), path, "cannot create dataspace");
  Handle dcpl = Plist(H5Pcreate(H5P_DATASET_CREATE));
  if (!dcpl.ok() || H5Pset_chunk(dcpl.get(), 2, chunk) < 0) Fail(file.path(), path, "cannot set chunking");
  if (!SetHistoryFilters(dcpl.get())) Fail(file.path(), path, "cannot set the compression filters");
  Handle lcpl = Plist(H5Pcreate(H5P_LINK_CREATE));
  if (!lcpl.ok() || H5Pset_create_intermediate_group(lcpl.get(), 1) < 0)
    Fail(file.path(), path, "cannot create link property list");
  Handle dset = Dataset(
      H5Dcreate2(file.id(), path.c_str(), H5T_IEEE_F64LE, space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT));
  if (!dset.ok()) Fail(file.path(), path, "cannot create dataset");
  if (!WriteStringAttr(dset.get(), "units", units)) Fail(file.path(), path, "cannot write attribute 'units'");
  buffer_.reserve(chunk_rows_ * cols_);
  dset_ = dset.release();
}

RowAppender::~RowAppender() {
  if (dset_ < 0) return;
  try {
    FlushBuffer();
  } catch (const Hdf5Error&) {
    // a destructor cannot report; FlushBuffer leaves the extent at the rows written
  }
  H5Dclose(dset_);
}

void RowAppender::Append(const double* row) {
  if (cols_ == 0) {
    // nothing to buffer: extend once a chunk's worth of rows has accumulated
    ++rows_;
    if (rows_ % chunk_rows_ == 0) FlushBuffer();
    return;
  }
  buffer_.insert(buffer_.end(), row, row + cols_);
  ++rows_;
  if (buffer_.size() >= chunk_rows_ * cols_) FlushBuffer();
}

void RowAppender::FlushBuffer() {
  if (dset_ < 0) return;
  const std::size_t pending = cols_ > 0 ? buffer_.size() / cols_ : 0;
  const hsize_t written = static_cast<hsize_t>(rows_ - pending);
  const hsize_t dims[2] = {static_cast<hsize_t>(rows_), static_cast<hsize_t>(cols_)};
  if (H5Dset_extent(dset_, dims) < 0) FailId(dset_, "cannot extend dataset");
  if (pending == 0) return;  // nothing to write (0 columns, or already flushed)

  const hsize_t start[2] = {written, 0};
  const hsize_t count[2] = {static_cast<hsize_t>(pending), static_cast<hsize_t>(cols_)};
  bool ok = false;
  {
    Handle file_space = Space(H5Dget_space(dset_));
    Handle mem_space = Space(H5Screate_simple(2, count, nullptr));
    ok = file_space.ok() && mem_space.ok() &&
         H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start, nullptr, count, nullptr) >= 0 &&
         H5Dwrite(dset_, H5T_NATIVE_DOUBLE, mem_space.get(), file_space.get(), H5P_DEFAULT, buffer_.data()) >= 0;
  }
  if (!ok) {
    // keep the stack for the message, then shrink back to the rows really written
    const std::string detail = StackDetail();
    const hsize_t back[2] = {written, static_cast<hsize_t>(cols_)};
    H5Dset_extent(dset_, back);
    H5Eclear2(H5E_DEFAULT);
    std::string msg =
        "HDF5 file '" + FileName(dset_) + "', object '" + ObjectName(dset_) + "': cannot write rows";
    if (!detail.empty()) msg += " (" + detail + ")";
    throw Hdf5Error(msg);
  }
  buffer_.clear();
}

}  // namespace haulsim::io
