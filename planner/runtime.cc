#include "planner/runtime.h"

#include <dlfcn.h>
#include <malloc.h>

#include <mutex>

#include <torch/torch.h>

namespace sgdb::planner {

int tuneRuntime(int threads) {
  static std::once_flag once;
  std::call_once(once, [] {
#if defined(__GLIBC__)
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
    // OpenBLAS exports openblas_set_num_threads; other BLAS libraries do not.
    using SetThreads = void (*)(int);
    if (auto* f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
      f(1);
  });
  const int previous = torch::get_num_threads();
  if (threads > 0 && threads != previous) torch::set_num_threads(threads);
  return previous;
}

}  // namespace sgdb::planner
