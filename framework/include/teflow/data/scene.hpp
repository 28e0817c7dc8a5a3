// teflow/data/scene.hpp — an ordered sequence of frames of one log, read lazily.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "teflow/core/export.hpp"
#include "teflow/data/frame.hpp"

namespace teflow {

class TEFLOW_API Scene {
 public:
  Scene() = default;
  virtual ~Scene();
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  virtual std::string name() const = 0;
  virtual int64_t size() const = 0;
  /// Read frame `index` (0-based, in time order). Throws DataError naming the file and frame.
  virtual Frame Read(int64_t index) const = 0;
  /// The key of frame `index` (its h5 group name or file stem). The default reads the frame;
  /// readers that know their keys answer without reading.
  virtual std::string FrameKey(int64_t index) const;
};

/// Every frame's key, in frame order (Scene::FrameKey of 0 .. size − 1).
TEFLOW_API std::vector<std::string> FrameKeys(const Scene& scene);

/// A scene held in memory (tests, synthetic data before it is written).
class TEFLOW_API InMemoryScene final : public Scene {
 public:
  InMemoryScene(std::string name, std::vector<Frame> frames);
  ~InMemoryScene() override;
  std::string name() const override { return name_; }
  int64_t size() const override { return static_cast<int64_t>(frames_.size()); }
  Frame Read(int64_t index) const override;
  std::string FrameKey(int64_t index) const override {
    return frames_.at(static_cast<std::size_t>(index)).key;
  }

 private:
  std::string name_;
  std::vector<Frame> frames_;
};

}  // namespace teflow
