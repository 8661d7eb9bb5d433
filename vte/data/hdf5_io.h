// Internal to vte_data: a thin RAII + absl::Status layer over the HDF5 C API.
// It includes <hdf5.h>, so only vte/data sources (and tests that add the HDF5
// include folders) may include it; the public API is trajectory_dataset.h.
//
// Messages returned here name the object ("observations: ...") but not the
// file; callers prefix the path.
#ifndef VTE_DATA_HDF5_IO_H_
#define VTE_DATA_HDF5_IO_H_

#include <hdf5.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"

namespace vte::hdf5 {

// Owns an hid_t and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle() = default;
  Handle(hid_t id, Closer closer) : id_(id), closer_(closer) {}
  Handle(Handle&& other) noexcept;
  Handle& operator=(Handle&& other) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  ~Handle();

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  // Closes now and reports failure (for files: the final flush).
  absl::Status Close();

 private:
  hid_t id_ = H5I_INVALID_HID;
  Closer closer_ = nullptr;
};

// Turns off HDF5's automatic printing of its error stack for the calling
// thread (the stack is per thread in thread-safe builds). Call before use.
void QuietErrors();

// `what` + ": " + the innermost message on this thread's HDF5 error stack.
absl::Status Error(absl::StatusCode code, absl::string_view what);

// Files: created exclusively (fails if `path` exists), with checksummed
// metadata (HDF5 1.8 object format, readable by HDF5 >= 1.8) and without
// HDF5's advisory file locks (unsupported on some network file systems).
absl::StatusOr<Handle> CreateFile(const std::string& path);
absl::StatusOr<Handle> OpenFile(const std::string& path, bool writable);

absl::StatusOr<Handle> CreateGroup(hid_t loc, const char* name);
absl::StatusOr<Handle> OpenGroup(hid_t loc, const char* name);

bool HasLink(hid_t loc, const char* name);
bool HasAttribute(hid_t loc, const char* name);
absl::Status DeleteLink(hid_t loc, const char* name);
absl::Status DeleteAttribute(hid_t loc, const char* name);

// Scalar attributes; strings are variable-length UTF-8 (what h5py writes for
// a Python str), integers int64.
absl::Status WriteStringAttribute(hid_t loc, const char* name,
                                  absl::string_view value);
absl::Status WriteIntAttribute(hid_t loc, const char* name, int64_t value);
absl::Status WriteStringArrayAttribute(hid_t loc, const char* name,
                                       const std::vector<std::string>& values);

// Readers accept fixed- or variable-length strings and any integer type.
absl::StatusOr<std::string> ReadStringAttribute(hid_t loc, const char* name);
absl::StatusOr<int64_t> ReadIntAttribute(hid_t loc, const char* name);
// A 1-D string array; an empty array of any type (or a null dataspace) reads
// as empty.
absl::StatusOr<std::vector<std::string>> ReadStringArrayAttribute(
    hid_t loc, const char* name);

enum class Dtype { kFloat32, kFloat64, kInt32, kInt64, kUint8 };
const char* DtypeName(Dtype dtype);
// "float32", "uint8", "string", "enum (bool)", ... for messages.
std::string DescribeType(hid_t type);

template <typename T>
constexpr Dtype DtypeOf();
template <>
constexpr Dtype DtypeOf<float>() {
  return Dtype::kFloat32;
}
template <>
constexpr Dtype DtypeOf<double>() {
  return Dtype::kFloat64;
}
template <>
constexpr Dtype DtypeOf<int32_t>() {
  return Dtype::kInt32;
}
template <>
constexpr Dtype DtypeOf<int64_t>() {
  return Dtype::kInt64;
}
template <>
constexpr Dtype DtypeOf<uint8_t>() {
  return Dtype::kUint8;
}

// Writes `data` (row-major, product(dims) elements) as a chunked dataset
// (first dimension unlimited) with shuffle + deflate(4) + Fletcher-32.
absl::Status WriteArray(hid_t loc, const char* name, Dtype dtype,
                        const void* data, absl::Span<const hsize_t> dims);
template <typename T>
absl::Status WriteArray(hid_t loc, const char* name, const std::vector<T>& v,
                        absl::Span<const hsize_t> dims) {
  return WriteArray(loc, name, DtypeOf<T>(), v.data(), dims);
}
// A 1-D variable-length UTF-8 string dataset, chunked, shuffled and deflated
// (HDF5 cannot checksum variable-length data).
absl::Status WriteStringArray(hid_t loc, const char* name,
                              const std::vector<std::string>& values);

absl::StatusOr<Handle> OpenDataset(hid_t loc, const char* name);
// Checks that dataset `dset` (named `name` in messages) has `rank`
// dimensions and is stored as exactly `dtype` (any byte order; kUint8 also
// accepts 1-byte integer enums such as numpy bool), and that its shape does
// not claim far more data than the file stores (DataLoss, so a corrupted shape
// is reported instead of allocated). Returns the shape.
absl::StatusOr<std::vector<hsize_t>> ArrayShape(hid_t dset, const char* name,
                                                Dtype dtype, int rank);
// Reads all of `dset` into `buf` (ArrayShape's product elements of `dtype`).
absl::Status ReadAll(hid_t dset, const char* name, Dtype dtype, void* buf);

// OpenDataset + ArrayShape + ReadAll.
template <typename T>
absl::Status ReadArray(hid_t loc, const char* name, int rank,
                       std::vector<hsize_t>* dims, std::vector<T>* out) {
  absl::StatusOr<Handle> dset = OpenDataset(loc, name);
  if (!dset.ok()) return dset.status();
  absl::StatusOr<std::vector<hsize_t>> shape =
      ArrayShape(dset->get(), name, DtypeOf<T>(), rank);
  if (!shape.ok()) return shape.status();
  size_t n = 1;
  for (hsize_t d : *shape) n *= static_cast<size_t>(d);
  out->assign(n, T{});
  *dims = *std::move(shape);
  if (n == 0) return absl::OkStatus();
  return ReadAll(dset->get(), name, DtypeOf<T>(), out->data());
}
// Foreign files (vte-trainer import): dataset `name` of any integer, float
// or integer-enum type (numpy bool), any size and byte order, converted to
// `dtype` as HDF5 reads it. InvalidArgument naming the stored type for
// anything else (strings, compounds), "is a group" for a group (a Dict
// observation space), "dataset is missing"; DataLoss as ArrayShape. Fills
// `dims` (any rank) and `out`.
absl::Status ReadConvertedArray(hid_t loc, const char* name, Dtype dtype,
                                std::vector<hsize_t>* dims,
                                std::vector<char>* out);
template <typename T>
absl::Status ReadConvertedArray(hid_t loc, const char* name,
                                std::vector<hsize_t>* dims,
                                std::vector<T>* out) {
  std::vector<char> bytes;
  if (absl::Status s =
          ReadConvertedArray(loc, name, DtypeOf<T>(), dims, &bytes);
      !s.ok()) {
    return s;
  }
  out->resize(bytes.size() / sizeof(T));
  if (!bytes.empty()) std::memcpy(out->data(), bytes.data(), bytes.size());
  return absl::OkStatus();
}

// A 1-D fixed- or variable-length string dataset.
absl::StatusOr<std::vector<std::string>> ReadStringArray(hid_t loc,
                                                         const char* name);

}  // namespace vte::hdf5

#endif  // VTE_DATA_HDF5_IO_H_
