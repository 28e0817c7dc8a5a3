#include "teflow/api/segmenter.hpp"

namespace teflow {

Segmenter::~Segmenter() = default;

}  // namespace teflow
