// A small RAII layer over the HDF5 C API (Debian 12 ships no HighFive).
// Every dataset written through it carries a `units` attribute.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace haulsim::io {

// The current UTC time as ISO 8601 (for the `created_utc` attributes).
std::string UtcNowIso();
// The current UTC time through strftime's `format` (at most 63 characters out).
std::string UtcNow(const char* format);

// True if an HDF5 file is still open: one whose close failed (its writes could not be
// completed). HDF5 1.10 crashes when it closes such a file at exit (H5F__close_cb), so
// the program then leaves with std::_Exit (the file is unusable anyway).
bool Hdf5ObjectsLeftOpen();

class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class H5File {
 public:
  enum class Mode { kCreate, kRead, kReadWrite };
  H5File(const std::string& path, Mode mode);  // kCreate truncates
  ~H5File();
  H5File(const H5File&) = delete;
  H5File& operator=(const H5File&) = delete;
  std::int64_t id() const { return id_; }
  const std::string& path() const { return path_; }
  void Flush();
  // Closes the file now; throws Hdf5Error if that fails (a write that could not be
  // completed, e.g. on a full disk), which the destructor cannot report.
  void Close();

  // Writing. Paths are absolute ("/summary/max_draft_force"); parent groups are created.
  void WriteScalar(const std::string& path, double value, const std::string& units);
  void WriteScalarInt(const std::string& path, std::int64_t value, const std::string& units);
  void WriteVector(const std::string& path, const std::vector<double>& v, const std::string& units);
  void WriteVectorInt(const std::string& path, const std::vector<std::int64_t>& v, const std::string& units);
  void WriteStrings(const std::string& path, const std::vector<std::string>& v, const std::string& units);
  // A (rows x cols) double matrix, row-major.
  void WriteMatrix(const std::string& path, std::size_t rows, std::size_t cols, const std::vector<double>& v,
                   const std::string& units);
  // Overwrite one element of an existing 1-D dataset (double, int64 or string).
  void WriteElement(const std::string& path, std::uint64_t index, double value);
  void WriteElementInt(const std::string& path, std::uint64_t index, std::int64_t value);
  void WriteElementString(const std::string& path, std::uint64_t index, const std::string& value);
  // Fixed-width strings (no heap: an element write touches only its own bytes, which
  // survives a kill like a number does). Longer strings are cut to `width` bytes.
  void WriteFixedStrings(const std::string& path, const std::vector<std::string>& v, std::size_t width,
                         const std::string& units);
  void WriteElementFixedString(const std::string& path, std::uint64_t index, const std::string& value);
  std::vector<std::string> ReadStrings(const std::string& path) const;
  // Creates a fixed-width string dataset of n empty strings without building it in
  // memory (unwritten elements read as the fill value, the empty string).
  void CreateFixedStrings(const std::string& path, std::size_t n, std::size_t width, const std::string& units);
  // The strings at the given indices only (a string vector of the dataset's length,
  // empty elsewhere), so a large dataset is never held whole.
  std::vector<std::string> ReadStringsAt(const std::string& path, const std::vector<std::uint64_t>& indices) const;
  // Attributes on an object (group or dataset, "/" for the root).
  void SetAttr(const std::string& object, const std::string& name, const std::string& value);
  void SetAttr(const std::string& object, const std::string& name, double value);
  void SetAttrStrings(const std::string& object, const std::string& name, const std::vector<std::string>& values);

  // Reading.
  bool Exists(const std::string& path) const;
  // Names of the members of a group (sorted); empty if it does not exist.
  std::vector<std::string> List(const std::string& group) const;
  // Unlinks an object (and what is under it) if it exists.
  void Remove(const std::string& path);
  double ReadScalar(const std::string& path) const;
  std::vector<double> ReadVector(const std::string& path) const;       // any rank, flattened
  std::vector<std::uint64_t> Shape(const std::string& path) const;
  std::string ReadAttrString(const std::string& object, const std::string& name) const;
  // A string-array attribute (empty if absent).
  std::vector<std::string> ReadAttrStrings(const std::string& object, const std::string& name) const;

 private:
  std::int64_t id_ = -1;
  std::string path_;
};

// The filters of the appended histories, set on a dataset-creation property list: the
// byte shuffle, then deflate at level 1 (when the library can deflate). Against deflate
// at level 4 alone, the case-study trip's histories come out 21 % smaller and are
// written in about half the time. The data are lossless either way. Returns false on
// an HDF5 error.
bool SetHistoryFilters(std::int64_t dcpl);

// An extendible 2-D double dataset (rows appended one at a time, chunked, shuffled and
// deflate-compressed: SetHistoryFilters).
class RowAppender {
 public:
  RowAppender(H5File& file, const std::string& path, std::size_t columns, const std::string& units);
  ~RowAppender();
  RowAppender(const RowAppender&) = delete;
  RowAppender& operator=(const RowAppender&) = delete;
  void Append(const double* row);
  std::size_t rows() const { return rows_; }

 private:
  void FlushBuffer();
  std::int64_t dset_ = -1;
  std::size_t cols_;
  std::size_t rows_ = 0;
  std::size_t chunk_rows_;
  std::vector<double> buffer_;  // pending rows, written a chunk at a time
};

}  // namespace haulsim::io
