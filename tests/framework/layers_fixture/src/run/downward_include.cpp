#include "teflow/core/upward_include.hpp"  // run reaching down: allowed
