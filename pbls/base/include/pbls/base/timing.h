/// @file timing.h
/// @brief Wall-clock timing for statistics and benchmarks: one steady clock,
/// elapsed seconds, and the median of repeated runs (the figure the
/// benchmarks quote, since single runs on a shared machine are noisy).
#pragma once

#include <algorithm>
#include <chrono>
#include <vector>

namespace pbls {

using Clock = std::chrono::steady_clock;

/// Seconds elapsed on the steady clock since `t0`.
inline double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// The median of a non-empty sample (the upper middle element for an even
/// count, so the value is always one that was measured).
inline double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// Runs `f` `reps` times (at least once) and returns the median wall time in seconds.
template <class F>
double median_seconds(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < std::max(reps, 1); ++i) {
    const auto t0 = Clock::now();
    f();
    t.push_back(seconds_since(t0));
  }
  return median(std::move(t));
}

}  // namespace pbls
