// Internal to planner/: not installed (public headers: cmake/SgdbInstall.cmake).
// Process-wide CPU runtime settings for LibTorch work (torch-free header).
//
// Measured on the 2-core development machine (training, 70-object scenes):
//   * OpenBLAS (Debian's libblas.so.3 alternative) starts its own thread pool;
//     together with LibTorch's intra-op threads the cores are oversubscribed:
//     26 samples/s at 2 torch threads, 66 with OpenBLAS held to 1 thread.
//   * glibc returns every freed block above 128 KiB to the kernel, so each batch
//     page-faults its activations in again: raising the mmap and trim
//     thresholds took a compact model from 111 to 194 samples/s.
#pragma once

namespace sgdb::planner {

// Sets LibTorch's intra-op threads to `threads` (> 0; <= 0 keeps the current
// number), holds OpenBLAS (when it is the BLAS in use) to one thread, and
// raises glibc's malloc mmap/trim thresholds to 64/256 MiB.  Idempotent; safe
// to call more than once.  Returns the previous LibTorch thread count.
int tuneRuntime(int threads);

}  // namespace sgdb::planner
