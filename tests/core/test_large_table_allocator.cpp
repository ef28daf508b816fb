// LargeTableAllocator: an ordinary allocator for small blocks; blocks of a huge page and more
// are aligned to it and, where the kernel offers transparent huge pages on request, backed by
// them.
#include <doctest/doctest.h>
#include <dlivo/core/large_table_allocator.hpp>

#include <cstdint>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>

namespace {

std::uintptr_t address_of(const void* p) {
  return reinterpret_cast<std::uintptr_t>(p);
}

/// The bracketed choice of a /sys/kernel/mm/transparent_hugepage/ setting, "" if unreadable.
std::string thp_setting(const std::string& name) {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/" + name);
  std::string line;
  std::getline(in, line);
  const auto open = line.find('['), close = line.find(']');
  return open == std::string::npos || close == std::string::npos
             ? std::string()
             : line.substr(open + 1, close - open - 1);
}

/// The rest of the line `field` (e.g. "AnonHugePages:") of the mapping that holds address a,
/// from /proc/self/smaps; "" if the file, the mapping or the field is not found.
std::string smaps_field_of_mapping(std::uintptr_t a, const std::string& field) {
  std::ifstream in("/proc/self/smaps");
  std::string line;
  bool inside = false;
  while (std::getline(in, line)) {
    unsigned long lo = 0, hi = 0;
    char dash = 0;
    std::istringstream head(line);
    if (head >> std::hex >> lo >> dash >> hi && dash == '-') {
      inside = lo <= a && a < hi;
      continue;
    }
    if (inside && line.rfind(field, 0) == 0) return line.substr(field.size());
  }
  return {};
}

/// AnonHugePages [kB] of the mapping that holds address a; -1 if not found.
long huge_kib_of_mapping(std::uintptr_t a) {
  const std::string kib = smaps_field_of_mapping(a, "AnonHugePages:");
  return kib.empty() ? -1 : std::stol(kib);
}

/// Whether the mapping that holds address a was advised for huge pages ("hg" in VmFlags).
bool advised_for_huge_pages(std::uintptr_t a) {
  std::istringstream flags(smaps_field_of_mapping(a, "VmFlags:"));
  std::string flag;
  while (flags >> flag)
    if (flag == "hg") return true;
  return false;
}

}  // namespace

TEST_CASE("LargeTableAllocator serves small and large vectors like std::allocator") {
  dlivo::LargeVector<std::uint64_t> small(1000);
  std::iota(small.begin(), small.end(), 0u);
  CHECK(small[999] == 999u);
  dlivo::LargeVector<std::uint64_t> large(3u << 20, 7u);  // 24 MiB
  CHECK(address_of(large.data()) % dlivo::detail::kHugePageBytes == 0);
  CHECK(large.front() == 7u);
  CHECK(large.back() == 7u);
  // Growth across the threshold moves the contents into an aligned block.
  dlivo::LargeVector<std::uint32_t> grown;
  for (std::uint32_t i = 0; i < (1u << 20); ++i) grown.push_back(i);
  CHECK(address_of(grown.data()) % dlivo::detail::kHugePageBytes == 0);
  CHECK(grown[123456] == 123456u);
  large.swap(small);
  CHECK(small.size() == (3u << 20));
  CHECK(dlivo::LargeTableAllocator<int>() == dlivo::LargeTableAllocator<double>());
}

TEST_CASE("a large table is backed by huge pages where the kernel grants them on request") {
#if defined(__linux__) && defined(__x86_64__)
  const std::string enabled = thp_setting("enabled");
  if (!enabled.empty()) {
    // Whatever the kernel's policy, a kernel with transparent huge pages records the advice
    // on the mapping: this holds on every such machine, granted pages or not.
    dlivo::LargeVector<std::uint64_t> advised(1u << 20, 1u);  // 8 MiB
    CHECK(advised_for_huge_pages(address_of(advised.data())));
  }
  const std::string defrag = thp_setting("defrag");
  // Only where a madvised region gets huge pages at its first touch (direct compaction): a
  // kernel that defers or never does so gives no guarantee to check.
  const bool granted_at_fault =
      (enabled == "madvise" || enabled == "always") &&
      (defrag == "madvise" || defrag == "always" || defrag == "defer+madvise");
  if (!granted_at_fault) {
    MESSAGE("transparent huge pages not granted at fault here (enabled: "
            << enabled << ", defrag: " << defrag << "): not checked");
    return;
  }
  dlivo::LargeVector<std::uint64_t> table(2u << 20, 0u);  // 16 MiB, touched by the fill
  const long huge_kib = huge_kib_of_mapping(address_of(table.data()));
  INFO("AnonHugePages of the table's mapping: " << huge_kib << " kB");
  CHECK(huge_kib >= 2048);
#else
  MESSAGE("huge page backing is checked on x86-64 Linux only");
#endif
}
