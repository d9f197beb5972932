// A UDP proxy between an AR.Drone client (our driver, or any other) and a drone (real or emulated)
// that injects LinkFaultModel faults on each channel. The client talks to listen_ip as if it were the
// drone; the proxy forwards to drone_ip from its own sockets and sends navdata back from
// listen_ip:navdata_port, so the client sees the drone's address and ports. No ROS.
//
// Channels (each its own schedule and random stream):
//   at        client -> drone  AT commands (UDP at_port)
//   navdata   drone -> client  navdata (UDP navdata_port)
//   uplink    client -> drone  the navdata subscription datagrams (UDP navdata_port)
// A Wi-Fi blackout cuts all three: give each the same phase.
// The configuration port (TCP control_port, 5559) is relayed untouched (TcpRelay), so a client behind
// the proxy can read the configuration back.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "pf_tracker/core/ardrone/ardrone_udp.hpp"
#include "pf_tracker/core/ardrone/at_command.hpp"
#include "pf_tracker/core/ardrone/navdata.hpp"
#include "pf_tracker/core/faults/link_faults.hpp"
#include "pf_tracker/core/faults/tcp_relay.hpp"

#include <memory>

namespace pf_tracker {
namespace faults {

struct LinkFaultProxyConfig {
  std::string listen_ip = "127.0.0.30";  ///< where the client sends (its drone_ip)
  std::string drone_ip = "127.0.0.31";   ///< the drone or emulator
  std::uint16_t navdata_port = ardrone::kNavdataPort;
  std::uint16_t at_port = ardrone::kAtPort;
  std::uint16_t control_port = ardrone::kControlPort;  ///< TCP configuration port, relayed
  bool relay_control = true;                           ///< false: no TCP relay (port left free)
  LinkFaultSchedule at, navdata, uplink;
  /// false: the schedules' clock starts with start(); true: datagrams pass untouched until
  /// startFaults() (a test strikes at the moment it chooses).
  bool wait_for_start = false;
  /// Throws std::invalid_argument naming the bad field.
  void validate() const;
};

/// Reads the channels' schedules from a faults YAML:
///   all: {loss_rate: 0.1, phases: [{start_s: 10, end_s: 12, blackout: true}]}   # every channel
///   navdata: {jitter_s: 0.03}                                                    # replaces `all` there
/// Throws std::invalid_argument naming `where` and the bad key.
void readLinkFaultsYaml(const std::string& yaml_text, const std::string& where, LinkFaultProxyConfig& config);

struct LinkFaultProxyCounters {
  LinkFaultCounters at, navdata, uplink;
  TcpRelayCounters control;  ///< the TCP configuration port (no faults)
};

class LinkFaultProxy {
 public:
  /// Validates the config and binds the sockets (std::runtime_error naming the address).
  explicit LinkFaultProxy(const LinkFaultProxyConfig& config);
  ~LinkFaultProxy();
  LinkFaultProxy(const LinkFaultProxy&) = delete;
  LinkFaultProxy& operator=(const LinkFaultProxy&) = delete;

  /// Starts the I/O thread; the schedules' clock starts now unless config.wait_for_start.
  void start();
  /// Starts the schedules' clock now (with wait_for_start); later calls do nothing.
  void startFaults();
  bool faultsStarted() const { return faults_started_; }
  void stop();
  LinkFaultProxyCounters counters() const;
  /// Seconds on the schedules' clock (0 before it started).
  double elapsedS() const;

 private:
  void run();
  double now() const;

  LinkFaultProxyConfig config_;
  ardrone::Endpoint drone_at_, drone_navdata_;
  ardrone::UdpSocket at_listen_, navdata_listen_, upstream_at_, upstream_navdata_;
  ardrone::WakeEvent wake_;
  LinkFaultModel at_model_, navdata_model_, uplink_model_;
  std::unique_ptr<TcpRelay> control_relay_;
  ardrone::Endpoint client_navdata_;  // where navdata goes back: the client's last subscription source
  mutable std::mutex mutex_;          // guards the models' counters for counters()
  std::chrono::steady_clock::time_point start_;
  std::atomic<bool> running_{false};
  std::atomic<bool> faults_started_{false};
  std::thread thread_;
};

}  // namespace faults
}  // namespace pf_tracker
