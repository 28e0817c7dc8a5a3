#pragma once
#include "teflow/run/upward.hpp"  // core reaching up: the check must refuse it
