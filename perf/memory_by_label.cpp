// A Kokkos Tools library that reports where the memory goes: every allocation by its View label,
// at the moment the live total was largest (the figure a resident-set measurement sees).
//   KOKKOS_PROFILE_LIBRARY=build/perf/libtumbler_memory_by_label.so build/perf/bench_drum SCENE ...
// (Kokkos 4: KOKKOS_TOOLS_LIBS=...). Prints to stderr when Kokkos finalises: the peak in MB and
// each label's share of it, largest first. Host and device spaces together, the space named.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "live_allocations.hpp"

namespace {
tumbler::perf::LiveAllocations allocations;
}  // namespace

// The layout Kokkos passes a memory space's name in.
struct SpaceHandle {
  char name[64];
};

extern "C" void kokkosp_init_library(int, std::uint64_t, std::uint32_t, void*) {}

extern "C" void kokkosp_allocate_data(SpaceHandle space, const char* label, const void* ptr, std::uint64_t size) {
  allocations.add(ptr, std::string(label) + " [" + space.name + "]", size);
}

extern "C" void kokkosp_deallocate_data(SpaceHandle, const char*, const void* ptr, std::uint64_t) { allocations.remove(ptr); }

extern "C" void kokkosp_finalize_library() {
  std::vector<std::pair<std::uint64_t, std::string>> rows;
  const std::uint64_t peak = allocations.peak();
  for (const auto& [key, bytes] : allocations.at_peak())
    if (bytes > 0) rows.emplace_back(bytes, key);
  std::sort(rows.rbegin(), rows.rend());
  std::fprintf(stderr, "Kokkos allocations at their peak: %.2f MB\n", double(peak) / 1e6);
  for (const auto& [bytes, key] : rows)
    std::fprintf(stderr, "%10.1f kB %5.1f%%  %s\n", double(bytes) / 1e3, 100.0 * double(bytes) / double(peak), key.c_str());
}
