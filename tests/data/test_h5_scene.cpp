// OpenSceneFlow HDF5 layout: the h5py-written fixture is read exactly and written back bit for bit;
// predictions are added as save.py does; bad files give messages naming file, group and key.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>
#include <map>

#include "../framework/test_helpers.hpp"
#include "h5_raw_contents.hpp"
#include "teflow/core/error.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/window_builder.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

std::string FixturePath() {
  return std::string(TEFLOW_SOURCE_DIR) + "/tests/data/fixtures/osf_scene.h5";
}

fs::path Scratch(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("teflow_h5_" + std::to_string(getpid()));
  fs::create_directories(dir);
  return dir / name;
}

using test::RawContents;

template <class F>
std::string DataErrorOf(F&& f) {
  return test::ErrorOf<DataError>(std::forward<F>(f));
}

TEST(H5Scene, ReadsTheH5pyFixtureExactly) {
  const H5Scene scene(FixturePath());
  EXPECT_EQ(scene.name(), "osf_scene");
  ASSERT_EQ(scene.size(), 3);
  EXPECT_EQ(scene.frame_keys()[0], "315966265259836000");
  const Frame f0 = scene.Read(0);
  EXPECT_EQ(f0.points.sizes(), (std::vector<int64_t>{7, 3}));
  EXPECT_EQ(f0.points.scalar_type(), torch::kFloat32);
  EXPECT_EQ(f0.pose.scalar_type(), torch::kFloat64);
  EXPECT_NEAR(f0.pose[0][3].item<double>(), 2500.0, 1e-3);
  EXPECT_EQ(f0.stored_dtype.at("pose"), torch::kFloat32);
  EXPECT_EQ(f0.ground_mask.scalar_type(), torch::kBool);
  EXPECT_EQ(f0.flow.sizes(), (std::vector<int64_t>{7, 3}));
  EXPECT_EQ(f0.eval_mask.sizes(), (std::vector<int64_t>{7}));  // stored (N, 1)
  EXPECT_EQ(f0.flow_category.scalar_type(), torch::kUInt8);
  EXPECT_EQ(f0.instance_id.scalar_type(), torch::kInt16);
  EXPECT_EQ(f0.dynamic.scalar_type(), torch::kBool);
  EXPECT_EQ(f0.cluster.scalar_type(), torch::kInt16);
  EXPECT_EQ(f0.lidar_id.scalar_type(), torch::kUInt8);
  ASSERT_TRUE(f0.extra.count("deflow"));
  EXPECT_TRUE(f0.extra.count("cluster"));
  EXPECT_NEAR(f0.timestamp_s, 315966265.259836, 1e-6);
  const Frame last = scene.Read(2);
  EXPECT_FALSE(last.flow.defined());  // the last frame of a log has no ground truth
  EXPECT_EQ(last.points.size(0), 8);
}

TEST(H5Scene, ReaderAndWriterRoundTripTheFixtureBitForBit) {
  const H5Scene scene(FixturePath());
  std::vector<Frame> frames;
  for (int64_t i = 0; i < scene.size(); ++i) frames.push_back(scene.Read(i));
  const std::string out = Scratch("roundtrip.h5").string();
  WriteH5Scene(out, frames);
  const auto original = RawContents(FixturePath());
  const auto written = RawContents(out);
  ASSERT_EQ(original.size(), written.size());
  EXPECT_EQ(original.size(), 37u);  // 15 + 14 + 8 datasets
  for (const auto& [name, data] : original) {
    ASSERT_TRUE(written.count(name)) << name;
    EXPECT_TRUE(written.at(name) == data) << "dataset " << name << " differs";
  }
  EXPECT_FALSE(fs::exists(out + ".tmp"));
}

TEST(H5Scene, PredictionsAreWrittenUnderTheMethodName) {
  const std::string out = Scratch("pred.h5").string();
  fs::copy_file(FixturePath(), out, fs::copy_options::overwrite_existing);
  const torch::Tensor flow = torch::arange(24, torch::kFloat32).reshape({8, 3});
  WriteH5Prediction(out, "315966265459818000", "teflow", flow);
  WriteH5Prediction(out, "315966265459818000", "teflow", flow * 2);  // replaces
  const Frame f = H5Scene(out).Read(2);
  ASSERT_TRUE(f.extra.count("teflow"));
  EXPECT_TRUE(torch::equal(f.extra.at("teflow"), flow * 2));
  EXPECT_NE(DataErrorOf([&] {
              WriteH5Prediction(out, "315966265459818000", "x", torch::zeros({7, 3}));
            }).find("a prediction is absolute flow for all 8 points"),
            std::string::npos);
  EXPECT_NE(DataErrorOf([&] {
              WriteH5Prediction(out, "315966265459818000", "flow", flow);
            }).find("cannot use the name of a layout key"),
            std::string::npos);
  EXPECT_NE(DataErrorOf([&] {
              WriteH5Prediction(out, "42", "x", flow);
            }).find("group 42: no such frame group"),
            std::string::npos);
}

// A file with one group holding the given datasets, written with the raw HDF5 API.
void WriteRaw(const std::string& path,
              const std::vector<std::pair<std::string, torch::Tensor>>& datasets) {
  hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hid_t group = H5Gcreate2(file, "100", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  for (const auto& [name, t] : datasets) {
    std::vector<hsize_t> dims(t.sizes().begin(), t.sizes().end());
    hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
    hid_t type = t.scalar_type() == torch::kInt32     ? H5T_NATIVE_INT32
                 : t.scalar_type() == torch::kFloat64 ? H5T_NATIVE_DOUBLE
                                                      : H5T_NATIVE_FLOAT;
    hid_t d = H5Dcreate2(group, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.contiguous().data_ptr());
    H5Dclose(d);
    H5Sclose(space);
  }
  H5Gclose(group);
  H5Fclose(file);
}

TEST(H5Scene, BadFilesNameFileGroupAndKey) {
  const std::string missing = Scratch("missing.h5").string();
  WriteRaw(missing, {{"lidar", torch::zeros({5, 3})}});
  std::string e = DataErrorOf([&] { H5Scene(missing).Read(0); });
  EXPECT_NE(e.find(missing + ": group 100: key 'pose': missing (every frame needs lidar and pose); "
                             "keys present: lidar"),
            std::string::npos)
      << e;

  const std::string dtype = Scratch("dtype.h5").string();
  WriteRaw(dtype, {{"lidar", torch::zeros({5, 3}, torch::kInt32)}, {"pose", torch::eye(4)}});
  e = DataErrorOf([&] { H5Scene(dtype).Read(0); });
  EXPECT_NE(e.find("group 100: key 'lidar': expected (N, 3) or more columns float32 (N = 5 "
                   "points), got (5, 3) int32"),
            std::string::npos)
      << e;

  const std::string shape = Scratch("shape.h5").string();
  WriteRaw(
      shape,
      {{"lidar", torch::zeros({5, 3})}, {"pose", torch::eye(4)}, {"flow", torch::zeros({5, 2})}});
  e = DataErrorOf([&] { H5Scene(shape).Read(0); });
  EXPECT_NE(e.find("key 'flow': expected (N, 3) float32 (N = 5 points), got (5, 2) float32"),
            std::string::npos)
      << e;

  const std::string truncated = Scratch("truncated.h5").string();
  {
    std::ifstream in(FixturePath(), std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  e = DataErrorOf([&] {
    const H5Scene scene(truncated);
    for (int64_t i = 0; i < scene.size(); ++i) scene.Read(i);
  });
  EXPECT_NE(e.find(truncated), std::string::npos) << e;

  const std::string text = Scratch("text.h5").string();
  std::ofstream(text) << "not hdf5\n";
  EXPECT_NE(DataErrorOf([&] { H5Scene{text}; }).find("not an HDF5 file"), std::string::npos);
  EXPECT_NE(DataErrorOf([&] { H5Scene{"/nonexistent/x.h5"}; }).find("no such file"),
            std::string::npos);
}

TEST(H5Scene, NanPointsAreKeptInTheFrameAndDroppedAndCountedByTheWindow) {
  Frame a, b;
  a.key = "1";
  b.key = "2";
  a.points = torch::tensor({{1.f, 2.f, 0.f}, {NAN, 0.f, 0.f}, {0.f, INFINITY, 0.f}});
  b.points = torch::zeros({0, 3});  // an empty frame is legal
  a.pose = b.pose = torch::eye(4, torch::kFloat64);
  const std::string path = Scratch("nan.h5").string();
  WriteH5Scene(path, {a, b});
  const H5Scene scene(path);
  EXPECT_EQ(scene.Read(0).size(), 3);
  EXPECT_EQ(scene.Read(1).size(), 0);
  const Window w = BuildWindow(scene, 0, WindowOptions());
  EXPECT_EQ(w.points.size(0), 1);
  EXPECT_EQ(w.dropped_nonfinite, 2);
  EXPECT_EQ(w.frames[0].points.size(0), 0);
}

TEST(H5Scene, WriterRejectsFramesThatBreakTheLayout) {
  Frame f;
  f.key = "1";
  f.points = torch::zeros({4, 3});
  f.pose = torch::eye(4, torch::kFloat64);
  f.flow = torch::zeros({3, 3});
  EXPECT_NE(
      DataErrorOf([&] {
        WriteH5Scene(Scratch("bad.h5").string(), {f});
      }).find("group 1: key 'flow': expected (N, 3) float32 (N = 4 points), got (3, 3) float32"),
      std::string::npos);
  Frame g = f;
  g.flow = torch::Tensor();
  EXPECT_NE(DataErrorOf([&] {
              WriteH5Scene(Scratch("dup.h5").string(), {g, g});
            }).find("unique, non-empty key"),
            std::string::npos);
}

}  // namespace
}  // namespace teflow
