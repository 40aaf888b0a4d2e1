#include "planner/info.h"

namespace sgdb::planner {
std::string_view torchVersion() { return TORCH_VERSION; }
}  // namespace sgdb::planner
