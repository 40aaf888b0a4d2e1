// Build information of the planner module (torch-free header).
#pragma once
#include <string_view>

namespace sgdb::planner {
// The LibTorch version the planner was built against, e.g. "1.13.1".
std::string_view torchVersion();
}  // namespace sgdb::planner
