// Polls `done` every 5 ms until it holds or `timeout_s` passes; true if it held.
// Header-only; include as "tests/support/wait.h".
#pragma once

#include <chrono>
#include <thread>

namespace rtfgo::test {

template <class F>
bool waitFor(F done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (!done()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return true;
}

}  // namespace rtfgo::test
