#pragma once
/// @file timer.hpp
/// Monotonic wall-clock stopwatch (steady_clock) for per-stage timings in result structs.

#include <chrono>

namespace frdac {

class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  [[nodiscard]] double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  [[nodiscard]] double elapsed_ms() const { return 1e3 * elapsed_s(); }
  [[nodiscard]] double elapsed_us() const { return 1e6 * elapsed_s(); }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace frdac
