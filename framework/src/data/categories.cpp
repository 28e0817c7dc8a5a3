#include "teflow/data/categories.hpp"

namespace teflow {

int Av2MetaClass(int category) {
  switch (category) {
    case 0:
      return 0;  // NONE
    case 19:
      return 1;  // REGULAR_VEHICLE
    case 2:
    case 6:
    case 7:
    case 11:
    case 18:
    case 20:
    case 25:
    case 26:
    case 27:
      return 2;  // OTHER_VEHICLES
    case 16:
    case 17:
    case 23:
    case 28:
      return 3;  // PEDESTRIAN
    case 3:
    case 4:
    case 14:
    case 15:
    case 29:
    case 30:
      return 4;  // WHEELED_VRU
    default:
      return -1;
  }
}

const std::array<const char*, kMetaClassCount>& MetaClassKeys() {
  static const std::array<const char*, kMetaClassCount> keys = {
      "background", "car", "other_vehicles", "pedestrian", "wheeled_vru"};
  return keys;
}

const std::array<const char*, kMetaClassCount>& MetaClassNames() {
  static const std::array<const char*, kMetaClassCount> names = {
      "BACKGROUND", "CAR", "OTHER_VEHICLES", "PEDESTRIAN", "WHEELED_VRU"};
  return names;
}

}  // namespace teflow
