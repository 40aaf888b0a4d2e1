// Precompiled header for planner/ sources (LibTorch is ~25 s per including file otherwise).
#pragma once
#include <torch/torch.h>
