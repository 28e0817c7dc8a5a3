#include "teflow/data/h5_scene.hpp"

#include <hdf5.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <set>

#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/data/label_keys.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// RAII for HDF5 identifiers.
class H5Id {
 public:
  H5Id(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~H5Id() {
    if (id_ >= 0) close_(id_);
  }
  H5Id(const H5Id&) = delete;
  H5Id& operator=(const H5Id&) = delete;
  H5Id(H5Id&& other) noexcept : id_(other.id_), close_(other.close_) { other.id_ = -1; }
  H5Id& operator=(H5Id&&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }
  /// Closes now (a file's close writes what HDF5 still holds): negative on failure.
  herr_t Close() {
    const herr_t status = id_ >= 0 ? close_(id_) : 0;
    id_ = -1;
    return status;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

void SilenceHdf5() {
  static const bool silenced = [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // we report errors ourselves
    return true;
  }();
  (void)silenced;
}

// The one table of OpenSceneFlow's per-frame datasets: the key, its accepted dtypes (the first
// is the one written for a frame that did not come from a file), its shape, the Frame field it
// fills and the dtype the field holds (Undefined: as stored). Reading, writing and the label export
// all go through it; "lidar" is the points (and any extra columns), handled apart.
struct KeySpec {
  const char* key;
  std::vector<torch::ScalarType> dtypes;  // first = canonical
  enum Shape { kPoints3, kPointsAtLeast3, kPerPoint, kPerPointOrColumn, kMatrix4 } shape;
  torch::Tensor Frame::*field;
  torch::ScalarType read_as;
};

const std::vector<KeySpec>& Layout() {
  using torch::kBool, torch::kFloat32, torch::kFloat64, torch::kUInt8, torch::kInt8, torch::kInt16;
  constexpr torch::ScalarType kStored = torch::ScalarType::Undefined;
  static const std::vector<KeySpec> layout = {
      {"lidar", {kFloat32}, KeySpec::kPointsAtLeast3, nullptr, kStored},
      {"pose", {kFloat32, kFloat64}, KeySpec::kMatrix4, &Frame::pose, kFloat64},
      {"ground_mask", {kBool, kUInt8}, KeySpec::kPerPoint, &Frame::ground_mask, kBool},
      {"flow", {kFloat32}, KeySpec::kPoints3, &Frame::flow, kStored},
      {"flow_is_valid", {kBool}, KeySpec::kPerPoint, &Frame::flow_is_valid, kStored},
      {"flow_category_indices",
       {kUInt8, kInt8},
       KeySpec::kPerPoint,
       &Frame::flow_category,
       kStored},
      {"flow_instance_id", {kInt16}, KeySpec::kPerPoint, &Frame::instance_id, kStored},
      {"ego_motion", {kFloat32, kFloat64}, KeySpec::kMatrix4, &Frame::ego_motion, kFloat64},
      {"eval_mask", {kBool}, KeySpec::kPerPointOrColumn, &Frame::eval_mask, kStored},
      {"lidar_id", {kUInt8, kFloat32}, KeySpec::kPerPoint, &Frame::lidar_id, kStored},
      {"lidar_dt", {kFloat32}, KeySpec::kPerPoint, &Frame::lidar_dt, kStored},
      {"dufo", {kUInt8}, KeySpec::kPerPoint, &Frame::dynamic, kBool},
      {"dufocluster", {kInt16}, KeySpec::kPerPoint, &Frame::cluster, kStored},
  };
  return layout;
}

const KeySpec* SpecOf(const std::string& key) {
  for (const KeySpec& s : Layout())
    if (key == s.key) return &s;
  return nullptr;
}

std::string Describe(torch::ScalarType t) {
  switch (t) {
    case torch::kBool:
      return "bool";
    case torch::kUInt8:
      return "uint8";
    case torch::kInt8:
      return "int8";
    case torch::kInt16:
      return "int16";
    case torch::kInt32:
      return "int32";
    case torch::kInt64:
      return "int64";
    case torch::kFloat32:
      return "float32";
    case torch::kFloat64:
      return "float64";
    default:
      return c10::toString(t);
  }
}

std::string DescribeShape(const std::vector<int64_t>& dims) {
  std::string s = "(";
  for (std::size_t i = 0; i < dims.size(); ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
  return s + (dims.size() == 1 ? ",)" : ")");
}

// The torch dtype of an HDF5 datatype, or nullopt for a type teflow does not read.
c10::optional<torch::ScalarType> DtypeOf(hid_t type) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (cls == H5T_FLOAT) {
    if (size == 4) return torch::kFloat32;
    if (size == 8) return torch::kFloat64;
  } else if (cls == H5T_INTEGER) {
    const bool is_signed = H5Tget_sign(type) == H5T_SGN_2;
    if (size == 1) return is_signed ? torch::kInt8 : torch::kUInt8;
    if (is_signed && size == 2) return torch::kInt16;
    if (is_signed && size == 4) return torch::kInt32;
    if (is_signed && size == 8) return torch::kInt64;
  } else if (cls == H5T_ENUM && size == 1 && H5Tget_nmembers(type) == 2) {
    return torch::kBool;  // h5py's bool: enum over int8 {FALSE = 0, TRUE = 1}
  }
  return c10::nullopt;
}

// A file datatype for a torch dtype, the way h5py writes it (little-endian; bool as an enum).
hid_t FileTypeOf(torch::ScalarType t) {
  switch (t) {
    case torch::kFloat32:
      return H5Tcopy(H5T_IEEE_F32LE);
    case torch::kFloat64:
      return H5Tcopy(H5T_IEEE_F64LE);
    case torch::kUInt8:
      return H5Tcopy(H5T_STD_U8LE);
    case torch::kInt8:
      return H5Tcopy(H5T_STD_I8LE);
    case torch::kInt16:
      return H5Tcopy(H5T_STD_I16LE);
    case torch::kInt32:
      return H5Tcopy(H5T_STD_I32LE);
    case torch::kInt64:
      return H5Tcopy(H5T_STD_I64LE);
    case torch::kBool: {
      hid_t e = H5Tenum_create(H5T_NATIVE_INT8);
      const int8_t no = 0, yes = 1;
      H5Tenum_insert(e, "FALSE", &no);
      H5Tenum_insert(e, "TRUE", &yes);
      return e;
    }
    default:
      return -1;
  }
}

hid_t MemTypeOf(torch::ScalarType t, hid_t file_type) {
  if (t == torch::kBool) return H5Tcopy(file_type);  // read the enum's int8 bytes as they are
  return H5Tget_native_type(file_type, H5T_DIR_ASCEND);
}

struct Context {
  std::string file;
  std::string group;
  std::string Where(const std::string& key) const {
    return file + ": group " + group + (key.empty() ? "" : ": key '" + key + "'");
  }
};

torch::Tensor ReadDataset(hid_t group, const std::string& key, const Context& ctx) {
  H5Id dataset(H5Dopen2(group, key.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw DataError(ctx.Where(key) + ": cannot open the dataset");
  H5Id space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0 || rank > 4)
    throw DataError(ctx.Where(key) + ": unsupported dataspace (rank " + std::to_string(rank) + ")");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  H5Id type(H5Dget_type(dataset.get()), H5Tclose);
  const auto dtype = DtypeOf(type.get());
  if (!dtype) {
    throw DataError(ctx.Where(key) + ": unsupported datatype (class " +
                    std::to_string(H5Tget_class(type.get())) + ", " +
                    std::to_string(H5Tget_size(type.get())) +
                    " bytes); teflow reads bool, uint8, int8, "
                    "int16, int32, int64, float32 and float64");
  }
  std::vector<int64_t> sizes(dims.begin(), dims.end());
  torch::Tensor out = torch::empty(sizes, torch::TensorOptions().dtype(*dtype));
  if (out.numel() > 0) {
    H5Id mem(MemTypeOf(*dtype, type.get()), H5Tclose);
    if (H5Dread(dataset.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data_ptr()) < 0) {
      throw DataError(ctx.Where(key) + ": reading failed (the file may be truncated or corrupt)");
    }
  }
  return out;
}

void CheckSpec(const KeySpec& spec, const torch::Tensor& t, int64_t n, const Context& ctx) {
  const auto dims = t.sizes().vec();
  bool shape_ok = false;
  std::string expected;
  switch (spec.shape) {
    case KeySpec::kPoints3:
      shape_ok = dims.size() == 2 && dims[0] == n && dims[1] == 3;
      expected = "(N, 3)";
      break;
    case KeySpec::kPointsAtLeast3:
      shape_ok = dims.size() == 2 && dims[1] >= 3;
      expected = "(N, 3) or more columns";
      break;
    case KeySpec::kPerPoint:
      shape_ok = dims.size() == 1 && dims[0] == n;
      expected = "(N,)";
      break;
    case KeySpec::kPerPointOrColumn:
      shape_ok =
          (dims.size() == 1 && dims[0] == n) || (dims.size() == 2 && dims[0] == n && dims[1] == 1);
      expected = "(N, 1) or (N,)";
      break;
    case KeySpec::kMatrix4:
      shape_ok = dims.size() == 2 && dims[0] == 4 && dims[1] == 4;
      expected = "(4, 4)";
      break;
  }
  const bool dtype_ok =
      std::find(spec.dtypes.begin(), spec.dtypes.end(), t.scalar_type()) != spec.dtypes.end();
  if (!shape_ok || !dtype_ok) {
    std::string accepted;
    for (std::size_t i = 0; i < spec.dtypes.size(); ++i)
      accepted += (i ? " or " : "") + Describe(spec.dtypes[i]);
    throw DataError(ctx.Where(spec.key) + ": expected " + expected + " " + accepted +
                    " (N = " + std::to_string(n) + " points), got " + DescribeShape(dims) + " " +
                    Describe(t.scalar_type()));
  }
}

std::vector<std::string> ListLinks(hid_t location) {
  std::vector<std::string> names;
  H5G_info_t info{};
  if (H5Gget_info(location, &info) < 0) return names;
  for (hsize_t i = 0; i < info.nlinks; ++i) {
    const ssize_t length =
        H5Lget_name_by_idx(location, ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (length < 0) continue;
    std::string name(static_cast<std::size_t>(length), '\0');
    H5Lget_name_by_idx(
        location, ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    names.push_back(name);
  }
  return names;
}

bool IsGroup(hid_t location, const std::string& name) {
  H5Id group(H5Gopen2(location, name.c_str(), H5P_DEFAULT), H5Gclose);  // errors are silenced
  return group.ok();
}

// Numeric order of timestamp strings; non-numeric names after, by name.
bool FrameOrder(const std::string& a, const std::string& b) {
  const bool da = !a.empty() && a.find_first_not_of("0123456789") == std::string::npos;
  const bool db = !b.empty() && b.find_first_not_of("0123456789") == std::string::npos;
  if (da && db) {
    const std::string ta = a.substr(std::min(a.find_first_not_of('0'), a.size() - 1));
    const std::string tb = b.substr(std::min(b.find_first_not_of('0'), b.size() - 1));
    if (ta.size() != tb.size()) return ta.size() < tb.size();
    return ta < tb;
  }
  if (da != db) return da;
  return a < b;
}

H5Id OpenFile(const std::string& path, unsigned flags) {
  SilenceHdf5();
  std::error_code ec;
  if (!fs::exists(path, ec)) throw DataError(path + ": no such file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    throw DataError(path + ": not an HDF5 file (or truncated before its superblock)");
  }
  H5Id file(H5Fopen(path.c_str(), flags, H5P_DEFAULT), H5Fclose);
  if (!file.ok()) throw DataError(path + ": cannot open the HDF5 file (truncated or corrupt?)");
  return file;
}

}  // namespace

std::string WhyH5FileDoesNotOpen(const std::string& path) {
  try {
    H5Id file = OpenFile(path, H5F_ACC_RDONLY);
    return "";
  } catch (const DataError& e) {
    return e.what();
  }
}

H5Scene::H5Scene(std::string path) : path_(std::move(path)) {
  H5Id file = OpenFile(path_, H5F_ACC_RDONLY);
  for (const std::string& name : ListLinks(file.get()))
    if (IsGroup(file.get(), name)) keys_.push_back(name);
  if (keys_.empty())
    throw DataError(path_ + ": no frame groups (expected one group per timestamp)");
  std::sort(keys_.begin(), keys_.end(), FrameOrder);
}

H5Scene::~H5Scene() = default;

std::string H5Scene::name() const { return fs::path(path_).stem().string(); }

Frame H5Scene::Read(int64_t index) const {
  if (index < 0 || index >= size()) {
    throw DataError(path_ + ": frame " + std::to_string(index) + " out of range [0, " +
                    std::to_string(size()) + ")");
  }
  const std::string& key = keys_[static_cast<std::size_t>(index)];
  const Context ctx{path_, key};
  H5Id file = OpenFile(path_, H5F_ACC_RDONLY);
  H5Id group(H5Gopen2(file.get(), key.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.ok()) throw DataError(ctx.Where("") + ": cannot open the group");
  const std::vector<std::string> names = ListLinks(group.get());
  for (const char* required : {"lidar", "pose"}) {
    if (std::find(names.begin(), names.end(), required) == names.end()) {
      std::string present;
      for (const std::string& n : names) present += (present.empty() ? "" : ", ") + n;
      throw DataError(ctx.Where(required) +
                      ": missing (every frame needs lidar and pose); keys present: " +
                      (present.empty() ? std::string("none") : present));
    }
  }

  Frame frame;
  frame.scene = name();
  frame.key = key;
  const bool numeric = !key.empty() && key.find_first_not_of("0123456789") == std::string::npos;
  frame.timestamp_s =
      numeric ? std::stod(key) * 1e-9 : static_cast<double>(index) * 0.1;  // AV2: ns
  const torch::Tensor lidar = ReadDataset(group.get(), "lidar", ctx);
  CheckSpec(*SpecOf("lidar"), lidar, lidar.dim() > 0 ? lidar.size(0) : 0, ctx);
  frame.points = lidar.slice(1, 0, 3).contiguous();
  const int64_t n = frame.points.size(0);

  for (const std::string& k : names) {
    torch::Tensor value = ReadDataset(group.get(), k, ctx);
    frame.stored_dtype[k] = value.scalar_type();
    const KeySpec* spec = SpecOf(k);
    if (!spec) {
      frame.extra[k] = value;
      continue;
    }
    CheckSpec(*spec, value, n, ctx);
    if (!spec->field) continue;                                                 // lidar: read above
    if (spec->shape == KeySpec::kPerPointOrColumn) value = value.reshape({n});  // eval_mask
    frame.*(spec->field) =
        spec->read_as == torch::ScalarType::Undefined ? value : value.to(spec->read_as);
  }
  if (lidar.size(1) > 3) frame.extra["lidar"] = lidar;  // keep the extra columns (e.g. intensity)
  return frame;
}

namespace {

void WriteDataset(hid_t group,
                  const std::string& key,
                  const torch::Tensor& value,
                  const std::string& where) {
  const torch::Tensor t = value.contiguous().cpu();
  std::vector<hsize_t> dims(t.sizes().begin(), t.sizes().end());
  H5Id space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  H5Id file_type(FileTypeOf(t.scalar_type()), H5Tclose);
  if (!file_type.ok())
    throw DataError(where + ": key '" + key + "': cannot store dtype " + Describe(t.scalar_type()));
  H5Id dataset(
      H5Dcreate2(
          group, key.c_str(), file_type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
      H5Dclose);
  if (!dataset.ok()) throw WriteError(where + ": key '" + key + "': cannot create the dataset");
  if (t.numel() > 0) {
    H5Id mem(MemTypeOf(t.scalar_type(), file_type.get()), H5Tclose);
    if (H5Dwrite(dataset.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data_ptr()) < 0) {
      throw WriteError(where + ": key '" + key + "': writing failed");
    }
  }
}

// The number of points of a frame group: the rows of its "lidar" dataset.
int64_t PointCount(hid_t group, const Context& ctx) {
  if (H5Lexists(group, "lidar", H5P_DEFAULT) <= 0)
    throw DataError(ctx.Where("lidar") + ": missing");
  H5Id dataset(H5Dopen2(group, "lidar", H5P_DEFAULT), H5Dclose);
  H5Id space(H5Dget_space(dataset.get()), H5Sclose);
  hsize_t dims[2] = {0, 0};
  if (!dataset.ok() || H5Sget_simple_extent_ndims(space.get()) != 2)
    throw DataError(ctx.Where("lidar") + ": not an (N, >=3) array");
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  return static_cast<int64_t>(dims[0]);
}

// Overwrite the existing dataset `key` of `group` with `t` when its type and shape are those `t`
// would be written with (no new file space, so relabelling a file does not grow it); replace it
// otherwise, or create it.
void ReplaceDataset(hid_t group,
                    const std::string& key,
                    const torch::Tensor& t,
                    const std::string& where) {
  if (H5Lexists(group, key.c_str(), H5P_DEFAULT) > 0) {
    bool same = false;
    {
      H5Id dataset(H5Dopen2(group, key.c_str(), H5P_DEFAULT), H5Dclose);
      H5Id type(H5Dget_type(dataset.get()), H5Tclose);
      H5Id space(H5Dget_space(dataset.get()), H5Sclose);
      H5Id wanted(FileTypeOf(t.scalar_type()), H5Tclose);
      std::vector<hsize_t> dims(
          static_cast<std::size_t>(std::max(0, H5Sget_simple_extent_ndims(space.get()))));
      H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
      same = wanted.ok() && H5Tequal(type.get(), wanted.get()) > 0 &&
             dims == std::vector<hsize_t>(t.sizes().begin(), t.sizes().end());
      if (same && t.numel() > 0) {
        H5Id mem(MemTypeOf(t.scalar_type(), wanted.get()), H5Tclose);
        if (H5Dwrite(dataset.get(), mem.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data_ptr()) < 0) {
          throw WriteError(where + ": key '" + key + "': writing failed");
        }
      }
    }
    if (same) return;
    if (H5Ldelete(group, key.c_str(), H5P_DEFAULT) < 0)
      throw DataError(where + ": key '" + key + "': cannot replace it");
  }
  WriteDataset(group, key, t, where);
}

// The tensor of `key` as it goes to disk: the stored dtype when the frame came from a file, the
// canonical one otherwise; eval_mask as (N, 1).
torch::Tensor ForDisk(const Frame& f, const std::string& key, const torch::Tensor& value) {
  const KeySpec* spec = SpecOf(key);
  torch::ScalarType dtype = spec ? spec->dtypes.front() : value.scalar_type();
  const auto stored = f.stored_dtype.find(key);
  if (stored != f.stored_dtype.end()) dtype = stored->second;
  torch::Tensor t = value.to(dtype);
  if (key == "eval_mask") t = t.reshape({-1, 1});
  return t;
}

}  // namespace

// The .h5 files are built in memory (HDF5's core driver, no backing store) and their finished
// image goes to disk through WriteFileAtomically: HDF5 never meets a full disk, so no half-closed
// file handle outlives a failed write (HDF5 would crash tidying it up at exit). `image`: an
// existing file's bytes to start from (WriteH5LabelsIntoScene), or empty for a new file. HDF5
// knows the file as `name`.in-memory, never a path on disk (opening an image under the name of a
// file that exists there fails).
H5Id InMemoryFile(const std::string& name, const std::string& image = "") {
  H5Id fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
  if (!fapl.ok() || H5Pset_fapl_core(fapl.get(), 1 << 20, /*backing_store=*/0) < 0)
    throw WriteError(name + ": cannot set up HDF5's in-memory driver");
  if (!image.empty() &&
      H5Pset_file_image(fapl.get(), const_cast<char*>(image.data()), image.size()) < 0)
    throw WriteError(name + ": cannot hand HDF5 the file's image");
  const std::string in_memory = name + ".in-memory";
  H5Id file(image.empty() ? H5Fcreate(in_memory.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, fapl.get())
                          : H5Fopen(in_memory.c_str(), H5F_ACC_RDWR, fapl.get()),
            H5Fclose);
  if (!file.ok()) throw WriteError(name + ": cannot create it in memory");
  return file;
}

// The bytes of the finished in-memory `file` (of `path`), which is closed.
std::string FileImage(H5Id& file, const std::string& path) {
  if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) throw WriteError(path + ": flushing failed");
  const ssize_t size = H5Fget_file_image(file.get(), nullptr, 0);
  std::string bytes(size > 0 ? static_cast<std::size_t>(size) : 0, '\0');
  if (size <= 0 || H5Fget_file_image(file.get(), bytes.data(), bytes.size()) != size)
    throw WriteError(path + ": HDF5 gave no file image");
  if (file.Close() < 0) throw WriteError(path + ": closing failed");
  return bytes;
}

void WriteH5Scene(const std::string& path, const std::vector<Frame>& frames) {
  SilenceHdf5();
  H5Id file = InMemoryFile(path);
  std::set<std::string> seen;
  for (const Frame& f : frames) {
    const std::string where = path + ": frame '" + f.key + "'";
    if (f.key.empty() || !seen.insert(f.key).second) {
      throw DataError(where + ": every frame needs a unique, non-empty key (its group name)");
    }
    if (!f.points.defined() || !f.pose.defined())
      throw DataError(where + ": points and pose are required");
    H5Id group(H5Gcreate2(file.get(), f.key.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Gclose);
    if (!group.ok()) throw WriteError(where + ": cannot create the group");
    const int64_t n = f.points.size(0);
    const Context ctx{path, f.key};
    auto put = [&](const std::string& key, const torch::Tensor& value) {
      if (!value.defined()) return;
      torch::Tensor t = ForDisk(f, key, value);
      if (const KeySpec* spec = SpecOf(key)) CheckSpec(*spec, t, n, ctx);
      WriteDataset(group.get(), key, t, where);
    };
    const auto lidar = f.extra.find("lidar");
    put("lidar", lidar != f.extra.end() ? lidar->second : f.points);
    for (const KeySpec& spec : Layout())
      if (spec.field) put(spec.key, f.*(spec.field));
    for (const auto& [key, value] : f.extra)
      if (key != "lidar") put(key, value);
  }
  WriteFileAtomically(path, FileImage(file, path));
}

void WriteH5Prediction(const std::string& path,
                       const std::string& frame_key,
                       const std::string& method,
                       const torch::Tensor& flow) {
  H5Id file = OpenFile(path, H5F_ACC_RDWR);
  const Context ctx{path, frame_key};
  H5Id group(H5Gopen2(file.get(), frame_key.c_str(), H5P_DEFAULT), H5Gclose);
  if (!group.ok()) throw DataError(ctx.Where("") + ": no such frame group");
  if (SpecOf(method)) {
    throw DataError(ctx.Where(method) + ": a prediction cannot use the name of a layout key");
  }
  const int64_t n = PointCount(group.get(), ctx);
  if (flow.dim() != 2 || flow.size(0) != n || flow.size(1) != 3) {
    throw DataError(ctx.Where(method) + ": a prediction is absolute flow for all " +
                    std::to_string(n) + " points, (N, 3) float32; got " +
                    DescribeShape(flow.sizes().vec()));
  }
  ReplaceDataset(group.get(), method, flow.to(torch::kFloat32).contiguous(), ctx.Where(""));
}

}  // namespace teflow

namespace teflow {

void WriteH5Labels(const std::string& path,
                   const std::vector<std::string>& frame_keys,
                   const std::vector<std::map<std::string, torch::Tensor>>& labels) {
  if (frame_keys.size() != labels.size()) {
    throw DataError(path + ": " + std::to_string(frame_keys.size()) + " frame keys for " +
                    std::to_string(labels.size()) + " frames of labels");
  }
  SilenceHdf5();
  H5Id file = InMemoryFile(path);
  for (std::size_t i = 0; i < frame_keys.size(); ++i) {
    const std::string where = path + ": frame '" + frame_keys[i] + "'";
    H5Id group(H5Gcreate2(file.get(), frame_keys[i].c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
               H5Gclose);
    if (!group.ok()) throw DataError(where + ": cannot create the group (duplicate frame key?)");
    for (const auto& [key, value] : labels[i]) WriteDataset(group.get(), key, value, where);
  }
  WriteFileAtomically(path, FileImage(file, path));
}

std::vector<std::map<std::string, torch::Tensor>> ReadH5Labels(
    const std::string& path, const std::vector<std::string>& frame_keys) {
  H5Id file = OpenFile(path, H5F_ACC_RDONLY);
  std::vector<std::map<std::string, torch::Tensor>> out(frame_keys.size());
  for (std::size_t i = 0; i < frame_keys.size(); ++i) {
    const Context ctx{path, frame_keys[i]};
    H5Id group(H5Gopen2(file.get(), frame_keys[i].c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.ok()) throw DataError(ctx.Where("") + ": no such frame group in the label file");
    for (const std::string& key : ListLinks(group.get()))
      out[i][key] = ReadDataset(group.get(), key, ctx);
  }
  return out;
}

}  // namespace teflow

namespace teflow {

void WriteH5LabelsIntoScene(const std::string& source,
                            const std::string& destination,
                            const std::vector<std::string>& frame_keys,
                            const std::vector<std::map<std::string, torch::Tensor>>& labels) {
  if (frame_keys.size() != labels.size()) {
    throw DataError(source + ": " + std::to_string(frame_keys.size()) + " frame keys for " +
                    std::to_string(labels.size()) + " frames of labels");
  }
  { H5Id probe = OpenFile(source, H5F_ACC_RDONLY); }  // a clear error for a missing or broken file
  const std::string image = ReadFileText(source);     // the copy, in memory
  H5Id file = InMemoryFile(destination, image);
  for (std::size_t i = 0; i < frame_keys.size(); ++i) {
    const Context ctx{source, frame_keys[i]};
    H5Id group(H5Gopen2(file.get(), frame_keys[i].c_str(), H5P_DEFAULT), H5Gclose);
    if (!group.ok())
      throw DataError(ctx.Where("") +
                      ": no such frame group (the scene changed since it was labelled?)");
    const int64_t n = PointCount(group.get(), ctx);
    for (const auto& [key, value] : labels[i]) {
      if (SpecOf(key) && !FindOpenSceneFlowLabelKey(key)) {
        throw DataError(ctx.Where(key) + ": a label cannot use the name of a scene dataset");
      }
      const torch::Tensor t = value.contiguous().cpu();
      if (t.dim() != 1 || t.size(0) != n) {
        throw DataError(ctx.Where(key) + ": a label has one value per point, (" +
                        std::to_string(n) + ",); got " + DescribeShape(t.sizes().vec()));
      }
      ReplaceDataset(group.get(), key, t, ctx.Where(""));
    }
  }
  WriteFileAtomically(destination, FileImage(file, destination));
}

}  // namespace teflow
