// A transparent TCP relay: connections to listen -> a new connection to upstream, bytes copied both
// ways until either side closes. The link fault proxy uses it for the AR.Drone's configuration port
// (TCP 5559), so a driver behind the proxy can still read the configuration back and verify it.
// It injects no faults (the configuration dump is read once per session; the UDP channels are where a
// poor Wi-Fi link shows). No ROS.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <thread>

#include "pf_tracker/core/ardrone/ardrone_udp.hpp"

namespace pf_tracker {
namespace faults {

struct TcpRelayCounters {
  std::uint64_t connections = 0;       ///< accepted client connections
  std::uint64_t upstream_failures = 0; ///< clients closed because the upstream did not answer
  std::uint64_t bytes_to_upstream = 0;
  std::uint64_t bytes_to_client = 0;
};

class TcpRelay {
 public:
  /// Binds the listening socket (std::runtime_error naming the address).
  TcpRelay(const ardrone::Endpoint& listen, const ardrone::Endpoint& upstream);
  ~TcpRelay();
  TcpRelay(const TcpRelay&) = delete;
  TcpRelay& operator=(const TcpRelay&) = delete;

  void start();
  void stop();
  TcpRelayCounters counters() const;

 private:
  void run();

  ardrone::Endpoint upstream_;
  ardrone::TcpListener listener_;
  ardrone::WakeEvent wake_;
  mutable std::mutex mutex_;
  TcpRelayCounters counters_;
  std::atomic<bool> running_{false};
  std::thread thread_;
};

}  // namespace faults
}  // namespace pf_tracker
