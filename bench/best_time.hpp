// Timing helper shared by the C++ bench tools (header only: fftw_reference.cpp is built by hand).
#pragma once

#include <algorithm>
#include <chrono>
#include <functional>

// Microseconds per call of body: the best of `trials` runs of `reps` calls (the least disturbed).
inline double best_us(const std::function<void()>& body, int reps, int trials) {
  double best = 1e300;
  for (int trial = 0; trial < trials; ++trial) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < reps; ++k) body();
    const auto t1 = std::chrono::steady_clock::now();
    best = std::min(best, std::chrono::duration<double, std::micro>(t1 - t0).count() / reps);
  }
  return best;
}
