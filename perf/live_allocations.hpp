// Live Kokkos allocations by key and their peak, fed from Kokkos's allocation callbacks
// (allocations are made from host code, one at a time). Used by bench_drum (the total) and by
// perf/memory_by_label.cpp (the keys at the peak).
#pragma once

#include <algorithm>
#include <cstdint>
#include <map>
#include <string>
#include <unordered_map>

namespace tumbler::perf {

class LiveAllocations {
 public:
  void add(const void* ptr, const std::string& key, std::uint64_t bytes) {
    live_[ptr] = {key, bytes};
    by_key_[key] += bytes;
    total_ += bytes;
    if (total_ > peak_) {
      peak_ = total_;
      at_peak_ = by_key_;
    }
  }
  void remove(const void* ptr) {
    const auto it = live_.find(ptr);
    if (it == live_.end()) return;
    by_key_[it->second.key] -= it->second.bytes;
    total_ -= it->second.bytes;
    live_.erase(it);
  }
  std::uint64_t peak() const { return peak_; }
  const std::map<std::string, std::uint64_t>& at_peak() const { return at_peak_; }

 private:
  struct Entry {
    std::string key;
    std::uint64_t bytes;
  };
  std::unordered_map<const void*, Entry> live_;
  std::map<std::string, std::uint64_t> by_key_, at_peak_;
  std::uint64_t total_ = 0, peak_ = 0;
};

}  // namespace tumbler::perf
