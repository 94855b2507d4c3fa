#include "shared/util/version.hpp"

namespace fdem {
const char* version() {
  return FDEM_VERSION_STRING;
}
} // namespace fdem
