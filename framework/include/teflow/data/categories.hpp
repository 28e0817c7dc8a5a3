// teflow/data/categories.hpp — AV2 category indices grouped into the meta-classes of the bucketed
// evaluation (reference/data-and-evaluation.md §3.3, §3.8).
#pragma once

#include <array>

#include "teflow/core/export.hpp"

namespace teflow {

/// Meta-classes in table order.
enum class MetaClass : int {
  kBackground = 0,
  kCar = 1,
  kOtherVehicles = 2,
  kPedestrian = 3,
  kWheeledVru = 4
};
inline constexpr int kMetaClassCount = 5;

/// The meta-class of an AV2 category index, or -1 for the ids the metric ignores (ANIMAL, BOLLARD,
/// CONSTRUCTION_BARREL/CONE, DOG, MESSAGE_BOARD_TRAILER, MOBILE_PEDESTRIAN_CROSSING_SIGN, SIGN,
/// STOP_SIGN, TRAFFIC_LIGHT_TRAILER) and for unknown ids.
TEFLOW_API int Av2MetaClass(int category);

/// "background", "car", "other_vehicles", "pedestrian", "wheeled_vru" (snake_case, for keys).
TEFLOW_API const std::array<const char*, kMetaClassCount>& MetaClassKeys();
/// "BACKGROUND", "CAR", "OTHER_VEHICLES", "PEDESTRIAN", "WHEELED_VRU" (for tables).
TEFLOW_API const std::array<const char*, kMetaClassCount>& MetaClassNames();

}  // namespace teflow
