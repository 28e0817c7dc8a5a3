// A plugin that reaches into the engine (the layer check's own test must refuse it).
#include "teflow/api/segmenter.hpp"
#include "teflow/run/experiment.hpp"
