// Private: the timing scopes that feed teflow/nn/conv_profile.hpp.
#pragma once

#include <chrono>
#include <cstdint>

namespace teflow::sparse::detail {

enum class ProfilePart { kRulebook = 0, kGather = 1, kGemm = 2, kScatter = 3, kFused = 4 };

/// Adds the scope's wall time to `part` when profiling is on.
class ProfileScope {
 public:
  explicit ProfileScope(ProfilePart part);
  ~ProfileScope();
  ProfileScope(const ProfileScope&) = delete;
  ProfileScope& operator=(const ProfileScope&) = delete;

 private:
  ProfilePart part_;
  bool on_;
  std::chrono::steady_clock::time_point start_;
};

void AddMacs(int64_t macs);

}  // namespace teflow::sparse::detail
