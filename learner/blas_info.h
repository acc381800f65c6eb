#pragma once
// Which BLAS this process really calls. Debian's LibTorch calls the system libblas.so.3,
// which the alternatives system may point at OpenBLAS or at the slow reference BLAS, so the
// benchmarks print it beside their figures.

#include <string>
#include <vector>

namespace unthrottle::learner {

struct BlasInfo {
  std::vector<std::string> libraries;  // mapped files named like *blas*, from /proc/self/maps
  std::string openblas_corename;       // openblas_get_corename(), empty when not OpenBLAS
  std::string openblas_config;         // openblas_get_config()
  int openblas_threads = 0;            // openblas_get_num_threads(), 0 when not OpenBLAS
  std::string coretype_env;            // $OPENBLAS_CORETYPE, empty when unset
};

BlasInfo DescribeBlas();

// One line per fact, for logs and benchmark headers.
std::string FormatBlasInfo(const BlasInfo& info);

// openblas_set_num_threads(threads) when OpenBLAS is loaded; returns whether it was.
bool SetBlasThreads(int threads);

// Ends OpenBLAS's worker threads, which its pthread build starts when the library loads
// (LibTorch links it), idle or not: blas_thread_shutdown_, what OpenBLAS's own fork handler
// calls. A later BLAS call that wants threads starts them again. Returns whether OpenBLAS is
// loaded. Serial mode calls it so that its process is one thread.
bool StopBlasThreads();

}  // namespace unthrottle::learner
