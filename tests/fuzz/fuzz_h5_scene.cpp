// libFuzzer target: the checks of the OpenSceneFlow .h5 scene reader (H5Scene). The fuzz bytes
// choose a well-formed HDF5 file's contents — frame groups, which layout keys (and strangers) each
// has, their HDF5 type, rank, dimensions and values (NaN, huge, negative included) — written with
// the HDF5 library; the reader must then return frames or throw DataError naming what is wrong.
// (Fuzzing the raw bytes instead would fuzz libhdf5's own parser, which is not teflow's code.)
#include <hdf5.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"

namespace {

class Bytes {
 public:
  Bytes(const uint8_t* data, size_t size) : data_(data), size_(size) {}
  uint8_t Next() { return at_ < size_ ? data_[at_++] : 0; }
  bool Done() const { return at_ >= size_; }

 private:
  const uint8_t* data_;
  size_t size_, at_ = 0;
};

const char* const kKeys[] = {"lidar",
                             "pose",
                             "ground_mask",
                             "flow",
                             "flow_is_valid",
                             "flow_category_indices",
                             "flow_instance_id",
                             "ego_motion",
                             "eval_mask",
                             "lidar_id",
                             "lidar_dt",
                             "dufo",
                             "dufocluster",
                             "prediction",
                             "extra_key"};
const hid_t* const kTypes[] = {&H5T_NATIVE_FLOAT,
                               &H5T_NATIVE_DOUBLE,
                               &H5T_NATIVE_UINT8,
                               &H5T_NATIVE_INT8,
                               &H5T_NATIVE_INT16,
                               &H5T_NATIVE_INT32,
                               &H5T_NATIVE_INT64,
                               &H5T_NATIVE_HBOOL};

void WriteDataset(hid_t group, const char* key, Bytes& in) {
  const hid_t type = *kTypes[in.Next() % 8];
  const int rank = in.Next() % 3 + 1;
  hsize_t dims[3] = {1, 1, 1};
  hsize_t count = 1;
  for (int d = 0; d < rank; ++d) {
    const uint8_t b = in.Next();
    dims[d] = b < 200 ? b % 9 : b;  // mostly small (0-8 points), sometimes up to 255
    count *= dims[d];
  }
  if (count > 4096) return;
  std::vector<uint8_t> values(count * H5Tget_size(type));
  for (uint8_t& v : values) v = in.Next();
  if (H5Tequal(type, H5T_NATIVE_FLOAT) > 0 || H5Tequal(type, H5T_NATIVE_DOUBLE) > 0) {
    // Mostly small finite numbers, so the reader gets past the dtype checks to the value checks.
    const bool single = H5Tequal(type, H5T_NATIVE_FLOAT) > 0;
    for (hsize_t i = 0; i < count; ++i) {
      const uint8_t b = values[i * (single ? 4 : 8)];
      if (b >= 16) {
        const double v = (static_cast<double>(b) - 128.0) / 8.0;
        if (single) {
          const float f = static_cast<float>(v);
          std::memcpy(&values[i * 4], &f, 4);
        } else {
          std::memcpy(&values[i * 8], &v, 8);
        }
      }
    }
  }
  const hid_t space = H5Screate_simple(rank, dims, nullptr);
  const hid_t set = H5Dcreate2(group, key, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (set >= 0) {
    if (count > 0) H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data());
    H5Dclose(set);
  }
  H5Sclose(space);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/teflow_fuzz_scene_" + std::to_string(getpid()) + ".h5";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Bytes in(data, size);
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) return 0;
  const int frames = in.Next() % 4;
  for (int f = 0; f < frames; ++f) {
    const std::string name =
        std::to_string(1000 + f * (in.Next() % 3 == 0 ? -1 : 1));  // sometimes out of order
    const hid_t group = H5Gcreate2(file, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (group < 0) continue;
    const int keys = in.Next() % 16;
    for (int k = 0; k < keys && !in.Done(); ++k) WriteDataset(group, kKeys[in.Next() % 15], in);
    H5Gclose(group);
  }
  H5Fclose(file);
  try {
    const teflow::H5Scene scene(path);
    for (int64_t i = 0; i < scene.size(); ++i) (void)scene.Read(i);
  } catch (const teflow::DataError&) {
  }
  return 0;
}
