#include "vte/data/hdf5_io.h"

#include <algorithm>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "vte/util/status_macros.h"

namespace vte::hdf5 {
namespace {

// Chunks of about this many bytes: large enough for deflate to work well,
// small enough to sit in HDF5's default 1 MiB per-dataset chunk cache when
// h5py users read rows at random.
constexpr size_t kChunkBytes = 512 * 1024;
constexpr unsigned kDeflateLevel = 4;
// Deflate cannot expand data by more than ~1032x; a shape claiming more than
// this many times the stored bytes (plus slack) is corrupted.
constexpr double kMaxCompressionRatio = 1100.0;
constexpr double kShapeSlackBytes = 1 << 20;

herr_t WalkInnermost(unsigned n, const H5E_error2_t* err, void* data) {
  auto* out = static_cast<std::string*>(data);
  if (n != 0) return 0;  // walking upward: entry 0 is the most specific
  if (err->desc != nullptr && err->desc[0] != '\0') {
    *out = err->desc;
  } else {
    char msg[256];
    if (H5Eget_msg(err->min_num, nullptr, msg, sizeof(msg)) > 0) *out = msg;
  }
  return 0;
}

std::string InnermostMessage() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, WalkInnermost, &msg);
  H5Eclear2(H5E_DEFAULT);
  if (msg.empty()) return "unknown HDF5 error";
  // Some HDF5 messages embed ctime()'s newline; keep ours to one line.
  return absl::StrReplaceAll(msg, {{"\n,", ","}, {"\n", " "}});
}

// Prefixes a failure of closing (flushing) `name` with "cannot write <name>".
absl::Status Named(const char* name, const absl::Status& s) {
  if (s.ok()) return s;
  return absl::Status(s.code(),
                      absl::StrCat("cannot write ", name, ": ", s.message()));
}

absl::StatusOr<Handle> Check(hid_t id, Handle::Closer closer,
                             absl::StatusCode code, absl::string_view what) {
  if (id < 0) return Error(code, what);
  return Handle(id, closer);
}

absl::StatusOr<Handle> FileAccessList() {
  VTE_ASSIGN_OR_RETURN(Handle fapl, Check(H5Pcreate(H5P_FILE_ACCESS), H5Pclose,
                                          absl::StatusCode::kInternal,
                                          "cannot create a file access list"));
  if (H5Pset_file_locking(fapl.get(), false, true) < 0) {
    return Error(absl::StatusCode::kInternal, "cannot disable file locking");
  }
  return fapl;
}

hid_t FileType(Dtype dtype) {
  switch (dtype) {
    case Dtype::kFloat32:
      return H5T_IEEE_F32LE;
    case Dtype::kFloat64:
      return H5T_IEEE_F64LE;
    case Dtype::kInt32:
      return H5T_STD_I32LE;
    case Dtype::kInt64:
      return H5T_STD_I64LE;
    case Dtype::kUint8:
      return H5T_STD_U8LE;
  }
  return H5T_STD_U8LE;
}

hid_t MemoryType(Dtype dtype) {
  switch (dtype) {
    case Dtype::kFloat32:
      return H5T_NATIVE_FLOAT;
    case Dtype::kFloat64:
      return H5T_NATIVE_DOUBLE;
    case Dtype::kInt32:
      return H5T_NATIVE_INT32;
    case Dtype::kInt64:
      return H5T_NATIVE_INT64;
    case Dtype::kUint8:
      return H5T_NATIVE_UINT8;
  }
  return H5T_NATIVE_UINT8;
}

size_t DtypeSize(Dtype dtype) {
  switch (dtype) {
    case Dtype::kFloat32:
    case Dtype::kInt32:
      return 4;
    case Dtype::kFloat64:
    case Dtype::kInt64:
      return 8;
    case Dtype::kUint8:
      return 1;
  }
  return 1;
}

bool TypeMatches(hid_t type, Dtype dtype) {
  const H5T_class_t cls = H5Tget_class(type);
  const size_t size = H5Tget_size(type);
  if (size != DtypeSize(dtype)) return false;
  switch (dtype) {
    case Dtype::kFloat32:
    case Dtype::kFloat64:
      return cls == H5T_FLOAT;
    case Dtype::kInt32:
    case Dtype::kInt64:
      return cls == H5T_INTEGER && H5Tget_sign(type) == H5T_SGN_2;
    case Dtype::kUint8:
      if (cls == H5T_INTEGER) return H5Tget_sign(type) == H5T_SGN_NONE;
      if (cls == H5T_ENUM) {
        Handle base(H5Tget_super(type), H5Tclose);
        return base.valid() && H5Tget_class(base.get()) == H5T_INTEGER;
      }
      return false;
  }
  return false;
}

// A memory type for reading strings stored as `file_type`.
absl::StatusOr<Handle> StringMemoryType(hid_t file_type) {
  Handle mem(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!mem.valid()) {
    return Error(absl::StatusCode::kInternal, "cannot create a string type");
  }
  const htri_t variable = H5Tis_variable_str(file_type);
  if (variable < 0)
    return Error(absl::StatusCode::kDataLoss, "bad string type");
  if (H5Tset_size(mem.get(), variable ? H5T_VARIABLE : H5Tget_size(file_type)) <
          0 ||
      H5Tset_cset(mem.get(), H5Tget_cset(file_type)) < 0 ||
      (!variable && H5Tset_strpad(mem.get(), H5Tget_strpad(file_type)) < 0)) {
    return Error(absl::StatusCode::kInternal, "cannot set up a string type");
  }
  return mem;
}

// Reads `n` strings stored as `file_type` with `read(mem_type, buffer)`.
template <typename ReadFn>
absl::StatusOr<std::vector<std::string>> ReadStrings(hid_t file_type,
                                                     hid_t space, size_t n,
                                                     absl::string_view what,
                                                     ReadFn read) {
  VTE_ASSIGN_OR_RETURN(Handle mem, StringMemoryType(file_type));
  std::vector<std::string> out;
  out.reserve(n);
  if (n == 0) return out;
  if (H5Tis_variable_str(file_type) > 0) {
    std::vector<char*> ptrs(n, nullptr);
    if (read(mem.get(), ptrs.data()) < 0) {
      return Error(absl::StatusCode::kDataLoss,
                   absl::StrCat("cannot read ", what));
    }
    for (char* p : ptrs) out.emplace_back(p == nullptr ? "" : p);
    H5Dvlen_reclaim(mem.get(), space, H5P_DEFAULT, ptrs.data());
    return out;
  }
  const size_t size = H5Tget_size(file_type);
  if (size == 0 || n > std::numeric_limits<size_t>::max() / size) {
    return absl::DataLossError(absl::StrCat(what, ": bad string size"));
  }
  std::vector<char> buf(n * size, '\0');
  if (read(mem.get(), buf.data()) < 0) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat("cannot read ", what));
  }
  const bool space_padded = H5Tget_strpad(file_type) == H5T_STR_SPACEPAD;
  for (size_t i = 0; i < n; ++i) {
    const char* p = buf.data() + i * size;
    size_t len = std::find(p, p + size, '\0') - p;
    if (space_padded) {
      while (len > 0 && p[len - 1] == ' ') --len;
    }
    out.emplace_back(p, len);
  }
  return out;
}

absl::StatusOr<Handle> OpenAttribute(hid_t loc, const char* name) {
  if (!HasAttribute(loc, name)) {
    return absl::InvalidArgumentError(
        absl::StrCat("attribute '", name, "' is missing"));
  }
  return Check(H5Aopen(loc, name, H5P_DEFAULT), H5Aclose,
               absl::StatusCode::kDataLoss,
               absl::StrCat("cannot open attribute '", name, "'"));
}

// Creates attribute `name` (replacing any existing one).
absl::StatusOr<Handle> CreateAttribute(hid_t loc, const char* name, hid_t type,
                                       hid_t space) {
  if (HasAttribute(loc, name)) VTE_RETURN_IF_ERROR(DeleteAttribute(loc, name));
  return Check(H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT),
               H5Aclose, absl::StatusCode::kInternal,
               absl::StrCat("cannot create attribute '", name, "'"));
}

absl::StatusOr<Handle> VariableStringType() {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  if (!type.valid() || H5Tset_size(type.get(), H5T_VARIABLE) < 0 ||
      H5Tset_cset(type.get(), H5T_CSET_UTF8) < 0) {
    return Error(absl::StatusCode::kInternal, "cannot create a string type");
  }
  return type;
}

// Chunked, compressed creation properties for a dataset of shape `dims`
// whose elements are `elem_size` bytes. HDF5 cannot checksum variable-length
// data (only the heap references are filtered), hence `checksum`.
absl::StatusOr<Handle> CompressedLayout(absl::Span<const hsize_t> dims,
                                        size_t elem_size, bool checksum,
                                        const char* name) {
  VTE_ASSIGN_OR_RETURN(Handle dcpl,
                       Check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose,
                             absl::StatusCode::kInternal,
                             "cannot create a dataset property list"));
  std::vector<hsize_t> chunk(dims.begin(), dims.end());
  size_t row_bytes = elem_size;
  for (size_t i = 1; i < dims.size(); ++i) {
    if (dims[i] == 0) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": dimension ", i, " must be positive"));
    }
    row_bytes *= dims[i];
  }
  const hsize_t rows = std::max<hsize_t>(1, kChunkBytes / row_bytes);
  chunk[0] = std::min(rows, std::max<hsize_t>(dims[0], 1));
  if (H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) <
          0 ||
      H5Pset_shuffle(dcpl.get()) < 0 ||
      H5Pset_deflate(dcpl.get(), kDeflateLevel) < 0 ||
      (checksum && H5Pset_fletcher32(dcpl.get()) < 0)) {
    return Error(
        absl::StatusCode::kInternal,
        absl::StrCat(name, ": cannot set up chunking and compression"));
  }
  return dcpl;
}

absl::StatusOr<Handle> CreateDataset(hid_t loc, const char* name, hid_t type,
                                     absl::Span<const hsize_t> dims,
                                     size_t elem_size, bool checksum) {
  if (dims.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": rank 0"));
  }
  if (HasLink(loc, name)) VTE_RETURN_IF_ERROR(DeleteLink(loc, name));
  std::vector<hsize_t> maxdims(dims.begin(), dims.end());
  maxdims[0] = H5S_UNLIMITED;
  VTE_ASSIGN_OR_RETURN(
      Handle space, Check(H5Screate_simple(static_cast<int>(dims.size()),
                                           dims.data(), maxdims.data()),
                          H5Sclose, absl::StatusCode::kInternal,
                          absl::StrCat(name, ": cannot create a dataspace")));
  VTE_ASSIGN_OR_RETURN(Handle dcpl,
                       CompressedLayout(dims, elem_size, checksum, name));
  return Check(H5Dcreate2(loc, name, type, space.get(), H5P_DEFAULT, dcpl.get(),
                          H5P_DEFAULT),
               H5Dclose, absl::StatusCode::kUnavailable,
               absl::StrCat("cannot create dataset ", name));
}

}  // namespace

Handle::Handle(Handle&& other) noexcept
    : id_(std::exchange(other.id_, H5I_INVALID_HID)),
      closer_(std::exchange(other.closer_, nullptr)) {}

Handle& Handle::operator=(Handle&& other) noexcept {
  if (this != &other) {
    Close().IgnoreError();
    id_ = std::exchange(other.id_, H5I_INVALID_HID);
    closer_ = std::exchange(other.closer_, nullptr);
  }
  return *this;
}

Handle::~Handle() { Close().IgnoreError(); }

absl::Status Handle::Close() {
  if (id_ < 0 || closer_ == nullptr) return absl::OkStatus();
  const herr_t rc = closer_(std::exchange(id_, H5I_INVALID_HID));
  if (rc < 0) return Error(absl::StatusCode::kUnavailable, "cannot close");
  return absl::OkStatus();
}

void QuietErrors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

absl::Status Error(absl::StatusCode code, absl::string_view what) {
  return absl::Status(code, absl::StrCat(what, ": ", InnermostMessage()));
}

absl::StatusOr<Handle> CreateFile(const std::string& path) {
  VTE_ASSIGN_OR_RETURN(Handle fapl, FileAccessList());
  if (H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V18, H5F_LIBVER_V18) < 0) {
    return Error(absl::StatusCode::kInternal,
                 "cannot set the file format version");
  }
  return Check(H5Fcreate(path.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get()),
               H5Fclose, absl::StatusCode::kUnavailable,
               "cannot create the file");
}

absl::StatusOr<Handle> OpenFile(const std::string& path, bool writable) {
  VTE_ASSIGN_OR_RETURN(Handle fapl, FileAccessList());
  return Check(H5Fopen(path.c_str(), writable ? H5F_ACC_RDWR : H5F_ACC_RDONLY,
                       fapl.get()),
               H5Fclose, absl::StatusCode::kDataLoss, "cannot open as HDF5");
}

absl::StatusOr<Handle> CreateGroup(hid_t loc, const char* name) {
  return Check(H5Gcreate2(loc, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Gclose, absl::StatusCode::kUnavailable,
               absl::StrCat("cannot create group ", name));
}

absl::StatusOr<Handle> OpenGroup(hid_t loc, const char* name) {
  if (!HasLink(loc, name)) {
    return absl::InvalidArgumentError(
        absl::StrCat("group ", name, " is missing"));
  }
  return Check(H5Gopen2(loc, name, H5P_DEFAULT), H5Gclose,
               absl::StatusCode::kDataLoss,
               absl::StrCat("cannot open group ", name));
}

bool HasLink(hid_t loc, const char* name) {
  const htri_t rc = H5Lexists(loc, name, H5P_DEFAULT);
  H5Eclear2(H5E_DEFAULT);
  return rc > 0;
}

bool HasAttribute(hid_t loc, const char* name) {
  const htri_t rc = H5Aexists(loc, name);
  H5Eclear2(H5E_DEFAULT);
  return rc > 0;
}

absl::Status DeleteLink(hid_t loc, const char* name) {
  if (H5Ldelete(loc, name, H5P_DEFAULT) < 0) {
    return Error(absl::StatusCode::kUnavailable,
                 absl::StrCat("cannot delete ", name));
  }
  return absl::OkStatus();
}

absl::Status DeleteAttribute(hid_t loc, const char* name) {
  if (H5Adelete(loc, name) < 0) {
    return Error(absl::StatusCode::kUnavailable,
                 absl::StrCat("cannot delete attribute '", name, "'"));
  }
  return absl::OkStatus();
}

absl::Status WriteStringAttribute(hid_t loc, const char* name,
                                  absl::string_view value) {
  VTE_ASSIGN_OR_RETURN(Handle type, VariableStringType());
  VTE_ASSIGN_OR_RETURN(Handle space, Check(H5Screate(H5S_SCALAR), H5Sclose,
                                           absl::StatusCode::kInternal,
                                           "cannot create a dataspace"));
  VTE_ASSIGN_OR_RETURN(Handle attr,
                       CreateAttribute(loc, name, type.get(), space.get()));
  const std::string copy(value);
  const char* p = copy.c_str();
  if (H5Awrite(attr.get(), type.get(), &p) < 0) {
    return Error(absl::StatusCode::kUnavailable,
                 absl::StrCat("cannot write attribute '", name, "'"));
  }
  return attr.Close();
}

absl::Status WriteIntAttribute(hid_t loc, const char* name, int64_t value) {
  VTE_ASSIGN_OR_RETURN(Handle space, Check(H5Screate(H5S_SCALAR), H5Sclose,
                                           absl::StatusCode::kInternal,
                                           "cannot create a dataspace"));
  VTE_ASSIGN_OR_RETURN(Handle attr,
                       CreateAttribute(loc, name, H5T_STD_I64LE, space.get()));
  if (H5Awrite(attr.get(), H5T_NATIVE_INT64, &value) < 0) {
    return Error(absl::StatusCode::kUnavailable,
                 absl::StrCat("cannot write attribute '", name, "'"));
  }
  return attr.Close();
}

absl::Status WriteStringArrayAttribute(hid_t loc, const char* name,
                                       const std::vector<std::string>& values) {
  VTE_ASSIGN_OR_RETURN(Handle type, VariableStringType());
  const hsize_t n = values.size();
  VTE_ASSIGN_OR_RETURN(
      Handle space,
      Check(H5Screate_simple(1, &n, nullptr), H5Sclose,
            absl::StatusCode::kInternal, "cannot create a dataspace"));
  VTE_ASSIGN_OR_RETURN(Handle attr,
                       CreateAttribute(loc, name, type.get(), space.get()));
  if (n > 0) {
    std::vector<const char*> ptrs;
    ptrs.reserve(values.size());
    for (const std::string& v : values) ptrs.push_back(v.c_str());
    if (H5Awrite(attr.get(), type.get(), ptrs.data()) < 0) {
      return Error(absl::StatusCode::kUnavailable,
                   absl::StrCat("cannot write attribute '", name, "'"));
    }
  }
  return attr.Close();
}

absl::StatusOr<std::string> ReadStringAttribute(hid_t loc, const char* name) {
  VTE_ASSIGN_OR_RETURN(Handle attr, OpenAttribute(loc, name));
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat("cannot read attribute '", name, "'"));
  }
  if (H5Tget_class(type.get()) != H5T_STRING) {
    return absl::InvalidArgumentError(absl::StrCat("attribute '", name, "' is ",
                                                   DescribeType(type.get()),
                                                   ", expected a string"));
  }
  if (H5Sget_simple_extent_npoints(space.get()) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("attribute '", name, "' must hold one string, found ",
                     H5Sget_simple_extent_npoints(space.get())));
  }
  VTE_ASSIGN_OR_RETURN(
      std::vector<std::string> v,
      ReadStrings(
          type.get(), space.get(), 1, absl::StrCat("attribute '", name, "'"),
          [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); }));
  return v[0];
}

absl::StatusOr<int64_t> ReadIntAttribute(hid_t loc, const char* name) {
  VTE_ASSIGN_OR_RETURN(Handle attr, OpenAttribute(loc, name));
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat("cannot read attribute '", name, "'"));
  }
  if (H5Tget_class(type.get()) != H5T_INTEGER) {
    return absl::InvalidArgumentError(absl::StrCat("attribute '", name, "' is ",
                                                   DescribeType(type.get()),
                                                   ", expected an integer"));
  }
  if (H5Sget_simple_extent_npoints(space.get()) != 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("attribute '", name, "' must hold one integer, found ",
                     H5Sget_simple_extent_npoints(space.get())));
  }
  int64_t value = 0;
  if (H5Aread(attr.get(), H5T_NATIVE_INT64, &value) < 0) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat("cannot read attribute '", name, "'"));
  }
  return value;
}

absl::StatusOr<std::vector<std::string>> ReadStringArrayAttribute(
    hid_t loc, const char* name) {
  VTE_ASSIGN_OR_RETURN(Handle attr, OpenAttribute(loc, name));
  Handle type(H5Aget_type(attr.get()), H5Tclose);
  Handle space(H5Aget_space(attr.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat("cannot read attribute '", name, "'"));
  }
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (H5Sget_simple_extent_type(space.get()) == H5S_NULL || n == 0) {
    return std::vector<std::string>();
  }
  if (H5Tget_class(type.get()) != H5T_STRING) {
    return absl::InvalidArgumentError(absl::StrCat("attribute '", name, "' is ",
                                                   DescribeType(type.get()),
                                                   ", expected strings"));
  }
  if (H5Sget_simple_extent_ndims(space.get()) != 1 || n < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "attribute '", name, "' must be a 1-D string array, found rank ",
        H5Sget_simple_extent_ndims(space.get())));
  }
  return ReadStrings(
      type.get(), space.get(), static_cast<size_t>(n),
      absl::StrCat("attribute '", name, "'"),
      [&](hid_t mem, void* buf) { return H5Aread(attr.get(), mem, buf); });
}

const char* DtypeName(Dtype dtype) {
  switch (dtype) {
    case Dtype::kFloat32:
      return "float32";
    case Dtype::kFloat64:
      return "float64";
    case Dtype::kInt32:
      return "int32";
    case Dtype::kInt64:
      return "int64";
    case Dtype::kUint8:
      return "uint8";
  }
  return "?";
}

std::string DescribeType(hid_t type) {
  const size_t bits = H5Tget_size(type) * 8;
  switch (H5Tget_class(type)) {
    case H5T_FLOAT:
      return absl::StrCat("float", bits);
    case H5T_INTEGER:
      return absl::StrCat(H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int",
                          bits);
    case H5T_STRING:
      return H5Tis_variable_str(type) > 0
                 ? std::string("variable-length string")
                 : absl::StrCat("fixed-length string of ", bits / 8, " bytes");
    case H5T_ENUM: {
      Handle base(H5Tget_super(type), H5Tclose);
      return absl::StrCat("enum of ",
                          base.valid() ? DescribeType(base.get()) : "?");
    }
    case H5T_BITFIELD:
      return absl::StrCat("bitfield", bits);
    case H5T_OPAQUE:
      return "opaque";
    case H5T_COMPOUND:
      return "compound";
    case H5T_REFERENCE:
      return "reference";
    case H5T_VLEN:
      return "variable-length sequence";
    case H5T_ARRAY:
      return "array";
    case H5T_TIME:
      return "time";
    default:
      return "unknown type";
  }
}

absl::Status WriteArray(hid_t loc, const char* name, Dtype dtype,
                        const void* data, absl::Span<const hsize_t> dims) {
  VTE_ASSIGN_OR_RETURN(Handle dset,
                       CreateDataset(loc, name, FileType(dtype), dims,
                                     DtypeSize(dtype), /*checksum=*/true));
  hsize_t n = 1;
  for (hsize_t d : dims) n *= d;
  if (n > 0 && H5Dwrite(dset.get(), MemoryType(dtype), H5S_ALL, H5S_ALL,
                        H5P_DEFAULT, data) < 0) {
    return Error(absl::StatusCode::kUnavailable,
                 absl::StrCat("cannot write ", name));
  }
  return Named(name, dset.Close());
}

absl::Status WriteStringArray(hid_t loc, const char* name,
                              const std::vector<std::string>& values) {
  VTE_ASSIGN_OR_RETURN(Handle type, VariableStringType());
  const hsize_t n = values.size();
  VTE_ASSIGN_OR_RETURN(
      Handle dset, CreateDataset(loc, name, type.get(), {n},
                                 H5Tget_size(type.get()), /*checksum=*/false));
  if (n > 0) {
    std::vector<const char*> ptrs;
    ptrs.reserve(values.size());
    for (const std::string& v : values) ptrs.push_back(v.c_str());
    if (H5Dwrite(dset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                 ptrs.data()) < 0) {
      return Error(absl::StatusCode::kUnavailable,
                   absl::StrCat("cannot write ", name));
    }
  }
  return Named(name, dset.Close());
}

absl::StatusOr<Handle> OpenDataset(hid_t loc, const char* name) {
  if (!HasLink(loc, name)) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": dataset is missing"));
  }
  VTE_ASSIGN_OR_RETURN(Handle dset, Check(H5Dopen2(loc, name, H5P_DEFAULT),
                                          H5Dclose, absl::StatusCode::kDataLoss,
                                          absl::StrCat(name, ": cannot open")));
  return dset;
}

// The dimensions of dataset `dset`'s `space` (any rank); DataLoss when at
// `element_bytes` a value they claim far more data than the file stores, so
// a corrupted shape is reported instead of allocated.
absl::StatusOr<std::vector<hsize_t>> StoredDims(hid_t dset, hid_t space,
                                                const char* name,
                                                size_t element_bytes) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(rank < 0 ? 0 : rank);
  if (rank < 0 || (rank > 0 && H5Sget_simple_extent_dims(space, dims.data(),
                                                         nullptr) < 0)) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read shape"));
  }
  double bytes = static_cast<double>(element_bytes);
  for (hsize_t d : dims) bytes *= static_cast<double>(d);
  const double stored = static_cast<double>(H5Dget_storage_size(dset));
  if (bytes > stored * kMaxCompressionRatio + kShapeSlackBytes) {
    return absl::DataLossError(absl::StrCat(name, ": shape claims ", bytes,
                                            " bytes but the file stores only ",
                                            stored, " (corrupted?)"));
  }
  return dims;
}

absl::StatusOr<std::vector<hsize_t>> ArrayShape(hid_t dset, const char* name,
                                                Dtype dtype, int rank) {
  Handle type(H5Dget_type(dset), H5Tclose);
  Handle space(H5Dget_space(dset), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read type and shape"));
  }
  if (!TypeMatches(type.get(), dtype)) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": stored as ", DescribeType(type.get()),
                     ", expected ", DtypeName(dtype)));
  }
  const int found_rank = H5Sget_simple_extent_ndims(space.get());
  if (found_rank != rank) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": expected ", rank, " dimension", rank == 1 ? "" : "s",
        ", found ", found_rank < 0 ? 0 : found_rank));
  }
  return StoredDims(dset, space.get(), name, DtypeSize(dtype));
}

absl::Status ReadAll(hid_t dset, const char* name, Dtype dtype, void* buf) {
  Handle file_type(H5Dget_type(dset), H5Tclose);
  if (!file_type.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read type"));
  }
  Handle enum_type;
  hid_t mem = MemoryType(dtype);
  if (H5Tget_class(file_type.get()) == H5T_ENUM) {
    // Read the raw values (e.g. numpy bool: FALSE = 0, TRUE = 1).
    enum_type =
        Handle(H5Tget_native_type(file_type.get(), H5T_DIR_ASCEND), H5Tclose);
    if (!enum_type.valid()) {
      return Error(absl::StatusCode::kDataLoss,
                   absl::StrCat(name, ": bad enum type"));
    }
    mem = enum_type.get();
  }
  if (H5Dread(dset, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, buf) < 0) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read (corrupted?)"));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> ReadStringArray(hid_t loc,
                                                         const char* name) {
  VTE_ASSIGN_OR_RETURN(Handle dset, OpenDataset(loc, name));
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read type and shape"));
  }
  if (H5Tget_class(type.get()) != H5T_STRING) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": stored as ", DescribeType(type.get()), ", expected strings"));
  }
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank != 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": expected 1 dimension, found ", rank < 0 ? 0 : rank));
  }
  hsize_t n = 0;
  if (H5Sget_simple_extent_dims(space.get(), &n, nullptr) < 0) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read shape"));
  }
  const double element_bytes =
      H5Tis_variable_str(type.get()) > 0 ? 16.0 : H5Tget_size(type.get());
  const double stored = static_cast<double>(H5Dget_storage_size(dset.get()));
  if (static_cast<double>(n) * element_bytes >
      stored * kMaxCompressionRatio + kShapeSlackBytes) {
    return absl::DataLossError(absl::StrCat(
        name, ": shape claims ", n, " strings but the file stores only ",
        stored, " bytes (corrupted?)"));
  }
  return ReadStrings(type.get(), space.get(), static_cast<size_t>(n), name,
                     [&](hid_t mem, void* buf) {
                       return H5Dread(dset.get(), mem, H5S_ALL, H5S_ALL,
                                      H5P_DEFAULT, buf);
                     });
}

absl::Status ReadConvertedArray(hid_t loc, const char* name, Dtype dtype,
                                std::vector<hsize_t>* dims,
                                std::vector<char>* out) {
  if (!HasLink(loc, name)) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": dataset is missing"));
  }
  if (Handle group(H5Gopen2(loc, name, H5P_DEFAULT), H5Gclose); group.valid()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": is a group (a Dict space?), expected a numeric array"));
  }
  VTE_ASSIGN_OR_RETURN(Handle dset, OpenDataset(loc, name));
  Handle type(H5Dget_type(dset.get()), H5Tclose);
  Handle space(H5Dget_space(dset.get()), H5Sclose);
  if (!type.valid() || !space.valid()) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read type and shape"));
  }
  const H5T_class_t cls = H5Tget_class(type.get());
  bool numeric = cls == H5T_FLOAT || cls == H5T_INTEGER;
  if (cls == H5T_ENUM) {
    Handle base(H5Tget_super(type.get()), H5Tclose);
    numeric = base.valid() && H5Tget_class(base.get()) == H5T_INTEGER;
  }
  if (!numeric) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": stored as ", DescribeType(type.get()), ", expected numbers"));
  }
  VTE_ASSIGN_OR_RETURN(*dims, StoredDims(dset.get(), space.get(), name,
                                         H5Tget_size(type.get())));
  size_t n = 1;
  for (hsize_t d : *dims) n *= static_cast<size_t>(d);
  out->assign(n * DtypeSize(dtype), 0);
  if (n == 0) return absl::OkStatus();
  // HDF5 converts integers and floats to the memory type on read; an enum
  // (numpy bool) is read as its raw integer values and widened here
  if (cls == H5T_ENUM) {
    Handle native(H5Tget_native_type(type.get(), H5T_DIR_ASCEND), H5Tclose);
    Handle base(H5Tget_super(type.get()), H5Tclose);
    const size_t size = native.valid() ? H5Tget_size(native.get()) : 0;
    if (!base.valid() || (size != 1 && size != 2 && size != 4 && size != 8)) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": stored as ",
                                                     DescribeType(type.get()),
                                                     ", expected numbers"));
    }
    std::vector<char> raw(n * size);
    if (H5Dread(dset.get(), native.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                raw.data()) < 0) {
      return Error(absl::StatusCode::kDataLoss,
                   absl::StrCat(name, ": cannot read (corrupted?)"));
    }
    const bool is_signed = H5Tget_sign(base.get()) == H5T_SGN_2;
    for (size_t i = 0; i < n; ++i) {
      const char* p = raw.data() + i * size;
      int64_t v = 0;
      if (size == 1)
        v = is_signed ? *reinterpret_cast<const int8_t*>(p)
                      : *reinterpret_cast<const uint8_t*>(p);
      if (size == 2)
        v = is_signed ? *reinterpret_cast<const int16_t*>(p)
                      : *reinterpret_cast<const uint16_t*>(p);
      if (size == 4)
        v = is_signed ? *reinterpret_cast<const int32_t*>(p)
                      : *reinterpret_cast<const uint32_t*>(p);
      if (size == 8) v = *reinterpret_cast<const int64_t*>(p);
      char* o = out->data() + i * DtypeSize(dtype);
      switch (dtype) {
        case Dtype::kFloat32:
          *reinterpret_cast<float*>(o) = static_cast<float>(v);
          break;
        case Dtype::kFloat64:
          *reinterpret_cast<double*>(o) = static_cast<double>(v);
          break;
        case Dtype::kInt32:
          *reinterpret_cast<int32_t*>(o) = static_cast<int32_t>(v);
          break;
        case Dtype::kInt64:
          *reinterpret_cast<int64_t*>(o) = v;
          break;
        case Dtype::kUint8:
          *reinterpret_cast<uint8_t*>(o) = static_cast<uint8_t>(v);
          break;
      }
    }
    return absl::OkStatus();
  }
  const hid_t mem = MemoryType(dtype);
  if (H5Dread(dset.get(), mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, out->data()) <
      0) {
    return Error(absl::StatusCode::kDataLoss,
                 absl::StrCat(name, ": cannot read (corrupted?)"));
  }
  return absl::OkStatus();
}

}  // namespace vte::hdf5
