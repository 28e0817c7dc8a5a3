#include "teflow/data/scene.hpp"

#include "teflow/core/error.hpp"

namespace teflow {

Scene::~Scene() = default;

std::string Scene::FrameKey(int64_t index) const { return Read(index).key; }

std::vector<std::string> FrameKeys(const Scene& scene) {
  std::vector<std::string> keys;
  for (int64_t i = 0; i < scene.size(); ++i) keys.push_back(scene.FrameKey(i));
  return keys;
}

InMemoryScene::InMemoryScene(std::string name, std::vector<Frame> frames)
    : name_(std::move(name)), frames_(std::move(frames)) {}
InMemoryScene::~InMemoryScene() = default;

Frame InMemoryScene::Read(int64_t index) const {
  if (index < 0 || index >= size()) {
    throw DataError("scene " + name_ + ": frame " + std::to_string(index) + " out of range [0, " +
                    std::to_string(size()) + ")");
  }
  return frames_[static_cast<std::size_t>(index)];
}

}  // namespace teflow
