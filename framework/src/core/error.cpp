// Out-of-line constructors and destructors: the key functions of the exception hierarchy.
#include "teflow/core/error.hpp"

namespace teflow {

#define TEFLOW_DEFINE_ERROR(Class, Base)                      \
  Class::Class(const std::string& message) : Base(message) {} \
  Class::~Class() = default;

Error::Error(const std::string& message) : std::runtime_error(message) {}
Error::~Error() = default;
TEFLOW_DEFINE_ERROR(ConfigError, Error)
TEFLOW_DEFINE_ERROR(PluginNotFoundError, Error)
TEFLOW_DEFINE_ERROR(PluginLoadError, Error)
TEFLOW_DEFINE_ERROR(PluginAbiError, PluginLoadError)
TEFLOW_DEFINE_ERROR(DuplicatePluginError, PluginLoadError)
TEFLOW_DEFINE_ERROR(DataError, Error)
TEFLOW_DEFINE_ERROR(ShapeError, Error)

#undef TEFLOW_DEFINE_ERROR

}  // namespace teflow
