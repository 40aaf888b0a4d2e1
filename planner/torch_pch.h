// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Precompiled header for planner/ sources (LibTorch is ~25 s per including file otherwise).
#pragma once
#include <torch/torch.h>
