// Nothing lost to a full disk or a stop signal: AtomicWrite's contract (the previous file intact,
// no temporary left, a WriteError naming the file, the cause and the free space), the project's
// writers on a full disk (the checkpoint, the model file, a label sidecar, a prediction / scene
// file, a PNG), and the stop-signal helpers.
//
// A full disk is made two ways: the temporary is a link to /dev/full (ENOSPC, "No space left on
// device"), or the process's file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored) is lowered so that
// every write past it fails with EFBIG, as a disk that fills mid-file does.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <torch/torch.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "teflow/api/backbone.hpp"
#include "teflow/core/error.hpp"
#include "teflow/core/files.hpp"
#include "teflow/core/stop_signal.hpp"
#include "teflow/data/h5_scene.hpp"
#include "teflow/data/synth.hpp"
#include "teflow/train/checkpoint.hpp"
#include "teflow/train/model_file.hpp"
#include "teflow/viz/image.hpp"
#include "test_helpers.hpp"

namespace teflow {
namespace {

namespace fs = std::filesystem;

// Every write of this process past `bytes` fails (EFBIG) while it lives.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    previous_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &previous_);
    rlimit limit = previous_;
    limit.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &limit);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &previous_);
    std::signal(SIGXFSZ, previous_handler_);
  }

 private:
  rlimit previous_{};
  void (*previous_handler_)(int) = nullptr;
};

// `path` exists with `content`, and no temporary is beside it.
void ExpectUntouched(const fs::path& path, const std::string& content) {
  EXPECT_EQ(ReadFileText(path.string()), content) << path;
  EXPECT_FALSE(fs::exists(path.string() + ".tmp")) << path;
}

// `f()` throws a WriteError naming `path`, containing `cause` and the free space.
template <class F>
void ExpectWriteError(F f, const fs::path& path, const std::string& cause) {
  try {
    f();
    ADD_FAILURE() << "expected a WriteError for " << path;
  } catch (const WriteError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind(path.string() + ": not written: ", 0), 0u) << what;
    EXPECT_NE(what.find(cause), std::string::npos) << what;
    EXPECT_NE(what.find(" MiB free in "), std::string::npos) << what;
    EXPECT_NE(what.find("the previous file, if any, is unchanged"), std::string::npos) << what;
  }
}

TEST(AtomicWrite, WritesThroughATemporaryAndCreatesFolders) {
  const fs::path dir = test::TempDir("atomic_write");
  const fs::path file = dir / "a/b/result.txt";
  WriteFileAtomically(file.string(), "first");
  WriteFileAtomically(file.string(), "second");
  ExpectUntouched(file, "second");
}

TEST(AtomicWrite, ANoSpaceDeviceLeavesThePreviousFileAndNoTemporary) {
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full";
  const fs::path dir = test::TempDir("atomic_full");
  const fs::path file = dir / "report.md";
  WriteFileAtomically(file.string(), "finished work");
  fs::create_symlink("/dev/full", file.string() + ".tmp");  // the next write fills the "disk"
  ExpectWriteError([&] { WriteFileAtomically(file.string(), std::string(4096, 'x')); },
                   file,
                   "No space left on device");
  ExpectUntouched(file, "finished work");
}

TEST(AtomicWrite, AWritersContentErrorIsRethrownAndAnyOtherFailureIsAWriteError) {
  const fs::path dir = test::TempDir("atomic_writer");
  const fs::path file = dir / "scene.h5";
  WriteFileAtomically(file.string(), "old");
  EXPECT_THROW(AtomicWrite(file.string(),
                           [](const std::string& tmp) {
                             WriteBytes(tmp, "half");
                             throw DataError("frame 3: points and pose are required");
                           }),
               DataError);
  ExpectUntouched(file, "old");
  ExpectWriteError(
      [&] {
        AtomicWrite(file.string(), [](const std::string& tmp) {
          WriteBytes(tmp, "half");
          throw std::runtime_error("unexpected pos 131648 vs 131544\nbacktrace ...");
        });
      },
      file,
      "unexpected pos 131648 vs 131544 (");
  ExpectUntouched(file, "old");
  // A folder that cannot be made: the WriteError names the file and the folder.
  WriteFileAtomically((dir / "plain").string(), "a file, not a folder");
  EXPECT_THROW(WriteFileAtomically((dir / "plain/x.txt").string(), "y"), WriteError);
}

TEST(AppendToFile, AppendsAndReportsAFullDisk) {
  const fs::path dir = test::TempDir("append");
  AppendToFile((dir / "log.csv").string(), "a\n");
  AppendToFile((dir / "log.csv").string(), "b\n");
  EXPECT_EQ(ReadFileText((dir / "log.csv").string()), "a\nb\n");
  const FileSizeLimit limit(4);
  EXPECT_THROW(AppendToFile((dir / "log.csv").string(), "more than four bytes\n"), WriteError);
}

class TinyBackbone final : public Backbone {
 public:
  TinyBackbone() { layer_ = register_module("layer", torch::nn::Linear(64, 256)); }
  BackboneNeeds Needs() const override { return BackboneNeeds::ForFrames(2); }
  std::vector<torch::Tensor> Forward(const Batch&) override { return {}; }

 private:
  torch::nn::Linear layer_{nullptr};
};

TEST(FullDisk, CheckpointAndModelFileKeepTheirPreviousVersion) {
  const fs::path dir = test::TempDir("full_checkpoint");
  TinyBackbone backbone;  // 16,640 parameters: ~67 kB of weights, ~200 kB with Adam's moments
  torch::optim::Adam adam(backbone.parameters());
  const auto loss = backbone.parameters().front().sum();
  loss.backward();
  adam.step();
  TrainProgress progress;
  progress.steps = 50;
  SaveCheckpoint(backbone, adam, progress, "config", (dir / "checkpoint.pt").string());
  SaveModelFile(backbone, ModelRecord{}, (dir / "model.pt").string());
  const std::string checkpoint = ReadFileText((dir / "checkpoint.pt").string());
  const std::string model = ReadFileText((dir / "model.pt").string());
  {
    const FileSizeLimit limit(16 * 1024);
    progress.steps = 100;
    ExpectWriteError(
        [&] {
          SaveCheckpoint(backbone, adam, progress, "config", (dir / "checkpoint.pt").string());
        },
        dir / "checkpoint.pt",
        "File too large");
    ExpectWriteError([&] { SaveModelFile(backbone, ModelRecord{}, (dir / "model.pt").string()); },
                     dir / "model.pt",
                     "File too large");
  }
  ExpectUntouched(dir / "checkpoint.pt", checkpoint);
  ExpectUntouched(dir / "model.pt", model);
}

TEST(FullDisk, ALabelSidecarAPredictionFileAndAPngKeepTheirPreviousVersion) {
  const fs::path dir = test::TempDir("full_h5");
  const std::vector<Frame> frames = GenerateSynthScene(SynthPresetNamed("smoke"), 1, 0, 3);
  std::vector<std::string> keys;
  std::vector<std::map<std::string, torch::Tensor>> labels;
  for (const Frame& f : frames) {
    keys.push_back(f.key);
    labels.push_back({{"dufo", torch::ones({f.points.size(0)}, torch::kUInt8)}});
  }
  const fs::path sidecar = dir / "labels/scene-0.h5", scene = dir / "pred/scene-0.h5",
                 png = dir / "bev/scene-0_1.png";
  WriteH5Labels(sidecar.string(), keys, labels);
  WriteH5Scene(scene.string(), frames);  // a prediction file is a scene file with its flows
  Image image(64, 48);
  image.WritePng(png.string());
  const std::string before_sidecar = ReadFileText(sidecar.string()),
                    before_scene = ReadFileText(scene.string()),
                    before_png = ReadFileText(png.string());
  {
    const FileSizeLimit limit(2048);
    ExpectWriteError([&] { WriteH5Labels(sidecar.string(), keys, labels); }, sidecar, "");
    ExpectWriteError([&] { WriteH5Scene(scene.string(), frames); }, scene, "");
  }
  {
    const FileSizeLimit limit(256);  // a white 640 x 480 PNG compresses to about a kilobyte
    ExpectWriteError([&] { Image(640, 480).WritePng(png.string()); }, png, "");
  }
  ExpectUntouched(sidecar, before_sidecar);
  ExpectUntouched(scene, before_scene);
  ExpectUntouched(png, before_png);
  EXPECT_EQ(WhyH5FileDoesNotOpen(sidecar.string()), "");
}

TEST(CacheFiles, ATruncatedH5FileIsNamedAsNotOpening) {
  const fs::path dir = test::TempDir("truncated");
  const fs::path file = dir / "scene-0.h5";
  WriteH5Scene(file.string(), GenerateSynthScene(SynthPresetNamed("smoke"), 1, 0, 3));
  EXPECT_EQ(WhyH5FileDoesNotOpen(file.string()), "");
  fs::resize_file(file, fs::file_size(file) / 2);
  EXPECT_NE(WhyH5FileDoesNotOpen(file.string()).find("truncated or corrupt"), std::string::npos);
  fs::resize_file(file, 4);  // not even its signature
  EXPECT_NE(WhyH5FileDoesNotOpen(file.string()).find("not an HDF5 file"), std::string::npos);
  EXPECT_NE(WhyH5FileDoesNotOpen((dir / "none.h5").string()).find("no such file"),
            std::string::npos);
}

TEST(StopSignal, ARecordedSignalThrowsOnceNoDeferralIsAlive) {
  SetStopSignalForTesting(0);
  EXPECT_NO_THROW(ThrowIfStopRequested("labels of scene-3", "go on with --resume"));
  SetStopSignalForTesting(SIGTERM);
  {
    const StopCheckDeferral defer;
    EXPECT_NO_THROW(ThrowIfStopRequested("labels of scene-3", "go on with --resume"));
  }
  try {
    ThrowIfStopRequested("labels of scene-3", "go on with --resume");
    ADD_FAILURE() << "expected StopRequested";
  } catch (const StopRequested& e) {
    EXPECT_EQ(e.signal(), SIGTERM);
    EXPECT_EQ(std::string(e.what()), "labels of scene-3: stopped by SIGTERM; go on with --resume");
  }
  EXPECT_EQ(SignalName(SIGINT), "SIGINT");
  SetStopSignalForTesting(0);
}

}  // namespace
}  // namespace teflow
