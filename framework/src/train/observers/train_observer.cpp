#include "teflow/train/train_observer.hpp"

namespace teflow {

// The defaults do nothing, so an observer overrides only the moments it watches.
TrainObserver::~TrainObserver() = default;
void TrainObserver::OnStart(TrainContext&) {}
TrainObserver::Decision TrainObserver::OnStep(TrainContext&, const StepEvent&) {
  return Decision::kContinue;
}
void TrainObserver::OnEpochEnd(TrainContext&, const EpochEvent&) {}
void TrainObserver::OnFinish(TrainContext&) {}
std::string TrainObserver::EpochEndPart() const { return ""; }

}  // namespace teflow
