// Shared by the gtests that fly an EmulatedDrone over real UDP on loopback (test/unit/ardrone,
// test/unit/faults): waiting for a condition, and ports of this process only.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <functional>
#include <thread>

namespace pf_tracker {
namespace test_support {

/// Polls `done` every 5 ms until it holds or timeout_s passes; returns its last value.
inline bool waitFor(const std::function<bool()>& done, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (done()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return done();
}

/// First of 8 ports (navdata, AT, control, FTP, FTP on "21", video, ...) for emulated drone `slot`
/// (0..9) of this process. The protocol does not care about the numbers; a block of 80 per process
/// keeps concurrent test runs on one machine (two `make test`) from sharing a socket.
inline std::uint16_t processPortBase(unsigned slot = 0) {
  return static_cast<std::uint16_t>(20000 + (static_cast<unsigned>(::getpid()) % 500u) * 80u + (slot % 10u) * 8u);
}

}  // namespace test_support
}  // namespace pf_tracker
