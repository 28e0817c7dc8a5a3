// Every dataset of an HDF5 file as raw facts (type class, size, sign, dims, bytes), read with the
// HDF5 C API directly, independent of teflow's reader: for checking files dataset by dataset.
#pragma once

#include <hdf5.h>

#include <map>
#include <string>
#include <vector>

namespace teflow {
namespace test {

struct RawDataset {
  int type_class;
  std::size_t type_size;
  int sign;
  std::vector<hsize_t> dims;
  std::vector<char> bytes;
  bool operator==(const RawDataset& o) const {
    return type_class == o.type_class && type_size == o.type_size && sign == o.sign &&
           dims == o.dims && bytes == o.bytes;
  }
};

inline std::map<std::string, RawDataset> RawContents(const std::string& path) {
  std::map<std::string, RawDataset> out;
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Ovisit(
      file,
      H5_INDEX_NAME,
      H5_ITER_INC,
      [](hid_t root, const char* name, const H5O_info_t* info, void* data) -> herr_t {
        if (info->type != H5O_TYPE_DATASET) return 0;
        auto& map = *static_cast<std::map<std::string, RawDataset>*>(data);
        hid_t d = H5Dopen2(root, name, H5P_DEFAULT);
        hid_t type = H5Dget_type(d), space = H5Dget_space(d);
        RawDataset r;
        r.type_class = H5Tget_class(type);
        r.type_size = H5Tget_size(type);
        r.sign = r.type_class == H5T_INTEGER ? H5Tget_sign(type) : -1;
        r.dims.resize(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
        H5Sget_simple_extent_dims(space, r.dims.data(), nullptr);
        r.bytes.resize(H5Dget_storage_size(d));
        hid_t mem = H5Tget_native_type(type, H5T_DIR_ASCEND);
        if (!r.bytes.empty()) H5Dread(d, mem, H5S_ALL, H5S_ALL, H5P_DEFAULT, r.bytes.data());
        H5Tclose(mem);
        H5Tclose(type);
        H5Sclose(space);
        H5Dclose(d);
        map[name] = r;
        return 0;
      },
      &out);
  H5Fclose(file);
  return out;
}

}  // namespace test
}  // namespace teflow
