// Resident memory of this process, for the per-frame column of timing.csv: flat over a long
// run means no per-frame growth (the maps are bounded, buffers are reused).
#pragma once

#include <cstdio>

#if defined(__linux__)
#include <unistd.h>
#endif

namespace dlivo_run {

/// Resident set size [MiB]; negative where the platform gives no cheap way to read it.
inline double resident_mib() {
#if defined(__linux__)
  // /proc/self/statm: total and resident size in pages; one small read, no allocation.
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return -1.0;
  long total = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &total, &resident);
  std::fclose(f);
  if (n != 2) return -1.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE)) /
         (1024.0 * 1024.0);
#else
  return -1.0;
#endif
}

}  // namespace dlivo_run
