// A Kokkos Tools library that reports where the memory goes: every allocation by its View label,
// at the moment the live total was largest (the figure a resident-set measurement sees).
//   KOKKOS_PROFILE_LIBRARY=build/perf/libtumbler_memory_by_label.so build/perf/bench_drum SCENE ...
// (Kokkos 4: KOKKOS_TOOLS_LIBS=...). Prints to stderr when Kokkos finalises: the peak in MB and
// each label's share of it, largest first. Host and device spaces together, the space named.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <map>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

namespace {
struct Allocation {
  std::string key;
  std::uint64_t bytes;
};
std::unordered_map<const void*, Allocation> live;
std::map<std::string, std::uint64_t> by_key, at_peak;
std::uint64_t total = 0, peak = 0;
}  // namespace

// The layout Kokkos passes a memory space's name in.
struct SpaceHandle {
  char name[64];
};

extern "C" void kokkosp_init_library(int, std::uint64_t, std::uint32_t, void*) {}

extern "C" void kokkosp_allocate_data(SpaceHandle space, const char* label, const void* ptr, std::uint64_t size) {
  const std::string key = std::string(label) + " [" + space.name + "]";
  live[ptr] = {key, size};
  by_key[key] += size;
  total += size;
  if (total > peak) {
    peak = total;
    at_peak = by_key;
  }
}

extern "C" void kokkosp_deallocate_data(SpaceHandle, const char*, const void* ptr, std::uint64_t) {
  const auto it = live.find(ptr);
  if (it == live.end()) return;
  by_key[it->second.key] -= it->second.bytes;
  total -= it->second.bytes;
  live.erase(it);
}

extern "C" void kokkosp_finalize_library() {
  std::vector<std::pair<std::uint64_t, std::string>> rows;
  for (const auto& [key, bytes] : at_peak)
    if (bytes > 0) rows.emplace_back(bytes, key);
  std::sort(rows.rbegin(), rows.rend());
  std::fprintf(stderr, "Kokkos allocations at their peak: %.2f MB\n", double(peak) / 1e6);
  for (const auto& [bytes, key] : rows)
    std::fprintf(stderr, "%10.1f kB %5.1f%%  %s\n", double(bytes) / 1e3, 100.0 * double(bytes) / double(peak), key.c_str());
}
