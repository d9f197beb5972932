// One emulated AR.Drone 2.0 speaking the real protocol (ARDRONE_PROTOCOL.md) on its own address,
// no ROS. UDP 5554 (navdata, sent from the 5554 socket to whoever last sent a datagram there),
// UDP 5556 (AT commands, CR / LF / CRLF, bare or SDK REF values), TCP 5559 (configuration dump),
// TCP 5551 and 21 (FTP serving version.txt, which ARDroneTool / ardrone_autonomy fetch first), TCP
// 5555 (PaVE-framed synthetic H.264). Firmware profiles (option sizes, version), multiconfig
// sessions (CAT_USER / CAT_APPLI keys need the session's CONFIG_IDS), the indoor/outdoor limit
// reload, altitude_max, navdata stopping 2 s after the last command, configuration traffic free of
// the flight latency.
// Flight state machine LANDED -> TAKING_OFF -> HOVERING / FLYING -> LANDING -> LANDED, emergency
// cut-out and reset, CONFIG + ACK handshake, bootstrap, com watchdog (hover after 250 ms without
// commands) and com lost (2 s), battery drain, command latency, and the flight dynamics of
// DESIGN.md section 5 (pf_tracker::DroneDynamics). Runs its own thread.
#pragma once

#include <Eigen/Core>

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "pf_tracker/core/ardrone/ardrone_ftp.hpp"
#include "pf_tracker/core/ardrone/ardrone_udp.hpp"
#include "pf_tracker/core/ardrone/at_command.hpp"
#include "pf_tracker/core/sim/drone_dynamics.hpp"
#include "pf_tracker/core/sim/link_impairments.hpp"
#include "pf_tracker/core/ardrone/navdata.hpp"

namespace pf_tracker {
namespace ardrone {

/// What differs between the firmwares a driver meets: version.txt and the navdata option sizes
/// (ARDRONE_PROTOCOL.md section 5: every option but demo may grow at its end).
struct FirmwareProfile {
  std::string name;
  std::string version;  ///< version.txt and general:num_version_soft
  std::array<std::uint16_t, kNavdataOptionCount> option_sizes = kNavdataOptionSizes;
};
/// Known profiles: "2.4.8" (the sizes of the real capture: pwm 76, magneto 75, wind 56, zimmu 216),
/// "2.4.8-grown" (pwm 92, magneto 83, wind 64, zimmu 216), "2.3.3-sdk" (zimmu 12 as the SDK's struct,
/// magneto 83). Which firmware sends which sizes was not verified on hardware: the profiles cover the
/// sizes recorded on real drones. Throws std::invalid_argument listing the names.
FirmwareProfile firmwareProfile(const std::string& name);
std::vector<std::string> firmwareProfileNames();

/// The multiconfig ids a drone holds (custom:session_id, profile_id, application_id; "00000000" =
/// no session). Once a session exists, CAT_USER / CAT_APPLI / CAT_SESSION keys are applied only
/// when the AT*CONFIG_IDS just before the CONFIG names these ids.
struct MulticonfigIds {
  std::string session = "00000000", profile = "00000000", application = "00000000";
  bool active() const { return session != "00000000"; }
};

struct EmulatedDroneConfig {
  std::string name = "drone1";
  std::string ip = "127.0.0.2";
  std::uint16_t navdata_port = kNavdataPort;
  std::uint16_t at_port = kAtPort;
  std::uint16_t control_port = kControlPort;
  std::uint16_t ftp_port = kFtpPort;     ///< serves version.txt (ARDroneTool's version check)
  std::uint16_t ftp_port_alt = 21;       ///< the same FTP server on the drone's port 21 too (0 = off)
  std::uint16_t video_port = kVideoPort; ///< TCP PaVE-framed video (a synthetic frame); 0 = off
  std::string firmware_profile = "2.4.8";  ///< see firmwareProfile()
  /// A multiconfig session already open on the drone (as FreeFlight leaves one); default: none.
  MulticonfigIds existing_session;
  /// Mode for clients that bind UDP 5554 on all addresses themselves (python-ardrone style), which
  /// cannot coexist with the drone's own 5554 socket on one machine: when > 0 the drone does not bind
  /// navdata_port; once AT commands arrive it sends navdata from an ephemeral port to (the AT
  /// sender's address, this port). 0 = off (the real drone's behaviour).
  std::uint16_t client_navdata_port = 0;
  /// Navdata stops this long after the last AT command (a new 5554 datagram resumes it) [s].
  double navdata_stop_s = 2.0;
  Eigen::Vector3d start_position_W = Eigen::Vector3d::Zero();  ///< [m], z = ground height
  double start_yaw_rad = 0.0;                                  ///< CCW from world +x [rad]
  double command_latency_s = 0.1;        ///< AT commands take effect this long after arrival [s]
  double takeoff_altitude_m = 0.8;       ///< climb target of a takeoff above the start height [m]
  double landing_speed_mps = 0.5;        ///< descent rate of a landing [m/s]
  double com_watchdog_s = 0.25;          ///< no command this long: bit 30 and hover [s]
  double com_lost_s = 2.0;               ///< no command this long: bit 13 (com lost) [s]
  double battery_start_percent = 100.0;  ///< [%]
  double battery_flight_minutes = 12.0;  ///< 100 % -> 0 % while the motors run [min]
  double vbat_low_percent = 20.0;        ///< VBAT_LOW (bit 15) below this [%]
  double demo_rate_hz = 15.0;            ///< navdata rate in demo / bootstrap mode [Hz]
  double full_rate_hz = 200.0;           ///< navdata rate with navdata_demo FALSE [Hz]
  double physics_rate_hz = 200.0;        ///< dynamics integration rate [Hz]
  /// Overrides the profile's version.txt when not empty.
  std::string firmware_version;
  /// Wind gusts: horizontal disturbance acceleration, a seeded Ornstein-Uhlenbeck process per axis
  /// with this standard deviation [m/s^2] (0 = no wind) and correlation time [s].
  double wind_gust_mps2 = 0.0;
  double wind_gust_time_constant_s = 2.0;
  unsigned wind_seed = 1;
  DynamicsParams dynamics;
  DroneLimits limits;                    ///< initial firmware limits; CONFIG changes them
  /// Wi-Fi link: latency jitter (on top of command_latency_s; commands stay in order), AT and
  /// navdata loss, navdata noise. Defaults: a perfect link.
  LinkImpairmentConfig link;
  /// Throws std::invalid_argument naming the field.
  void validate() const;
};

/// A consistent snapshot of the emulated drone (for /sim/<name>/truth and tests).
struct EmulatorSnapshot {
  DynamicsState dynamics;                ///< world frame ENU
  std::uint32_t drone_state = 0;         ///< the navdata state word
  ControlState control_state = ControlState::kLanded;
  double battery_percent = 0.0;
  bool subscribed = false;               ///< a client asked for navdata
  // Last PCMD received (at arrival, before the latency).
  bool pcmd_progressive = false;
  float pcmd_roll = 0.f, pcmd_pitch = 0.f, pcmd_gaz = 0.f, pcmd_yaw = 0.f;
  double pcmd_age_s = -1.0;              ///< since the last PCMD arrived; -1 never
  double hover_since_s = -1.0;           ///< since arriving PCMDs switched to hover; -1 progressive
  bool watchdog_hold = false;            ///< the com watchdog is holding hover
  std::uint32_t last_ref = 0;
  std::uint64_t at_accepted = 0, at_rejected = 0, navdata_sent = 0;
  std::uint64_t configs_applied = 0, ftrims = 0;
  std::uint64_t configs_ignored = 0;     ///< CONFIGs refused for want of the session's CONFIG_IDS
  std::uint64_t video_frames_sent = 0;
  double altitude_max_m = 3.0;           ///< control:altitude_max in effect [m]
  DroneLimits limits;                    ///< limits in effect
};

class EmulatedDrone {
 public:
  using Clock = std::chrono::steady_clock;
  /// Validates the configuration and binds ip:5554, ip:5556 (UDP) and ip:5559 (TCP); throws
  /// std::invalid_argument / std::runtime_error naming what failed.
  explicit EmulatedDrone(const EmulatedDroneConfig& config);
  ~EmulatedDrone();
  EmulatedDrone(const EmulatedDrone&) = delete;
  EmulatedDrone& operator=(const EmulatedDrone&) = delete;

  void start();
  void stop();
  EmulatorSnapshot snapshot() const;
  const EmulatedDroneConfig& config() const { return config_; }
  /// The configuration dump text (`section:key = value` lines), as sent on TCP 5559.
  std::string configDump() const;
  /// What could not be set up but does not stop the drone (e.g. FTP on port 21 without root).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  struct Queued {
    Clock::time_point due;
    AtCommand command;
  };
  void run();
  void receiveCommands(Clock::time_point now);
  void receiveSubscriptions();
  void serviceTcp();
  void apply(const AtCommand& c, Clock::time_point now);
  void applyConfig(const std::string& key, const std::string& value);
  void rebuildDynamics();
  std::string configDumpLocked() const;
  void serviceVideo(Clock::time_point now);
  void step(Clock::time_point now, double dt);
  void sendNavdata(Clock::time_point now);
  std::uint32_t stateWord() const;
  bool airborne() const;

  EmulatedDroneConfig config_;
  UdpSocket navdata_socket_, at_socket_;
  std::unique_ptr<TcpListener> tcp_;
  std::unique_ptr<MiniFtpServer> ftp_, ftp_alt_;
  std::vector<std::string> warnings_;
  std::unique_ptr<TcpListener> video_;
  std::vector<FileDescriptor> video_clients_;
  Clock::time_point next_video_frame_{};
  std::uint32_t video_frame_number_ = 0;
  std::uint64_t video_frames_sent_ = 0;
  FirmwareProfile profile_;
  MulticonfigIds ids_;                 // what the drone holds
  MulticonfigIds pending_ids_;         // from the last AT*CONFIG_IDS, for the next CONFIG only
  bool pending_ids_valid_ = false;
  DroneLimits indoor_limits_, outdoor_limits_;
  bool outdoor_ = false;
  double altitude_max_m_ = 3.0;
  std::uint64_t configs_ignored_ = 0;
  Clock::time_point last_subscription_{};
  std::vector<FileDescriptor> tcp_clients_;
  WakeEvent wake_;
  std::thread thread_;
  std::atomic<bool> running_{false};
  mutable std::mutex mutex_;  // guards everything below (the thread holds it while stepping)

  AtDecoder decoder_;
  std::deque<Queued> queue_;
  DroneDynamics dynamics_;
  DroneLimits limits_;
  ControlState control_ = ControlState::kLanded;
  bool emergency_ = false, select_prev_ = false, start_level_ = false;
  bool ack_ = false, bootstrap_ = true, demo_ = false, com_watchdog_bit_ = false, com_lost_bit_ = false;
  std::uint32_t options_mask_ = kDemoOptionsMask;
  std::uint32_t last_ref_ = 0;
  // PCMD in effect (after latency)
  bool pcmd_progressive_ = false;
  CommandFractions pcmd_fractions_;
  // PCMD as received (before latency), for the snapshot
  bool rx_progressive_ = false;
  float rx_roll_ = 0, rx_pitch_ = 0, rx_gaz_ = 0, rx_yaw_ = 0;
  Clock::time_point rx_pcmd_time_{}, rx_hover_since_{};
  bool rx_pcmd_seen_ = false;
  Clock::time_point last_command_{}, start_time_{}, next_navdata_{};
  bool watchdog_hold_ = false;
  double battery_percent_ = 100.0;
  double ground_z_m_ = 0.0;
  Endpoint subscriber_;
  std::uint32_t navdata_sequence_ = 0;
  std::map<std::string, std::string> settings_;
  bool dump_requested_ = false;
  std::uint64_t navdata_sent_ = 0, configs_applied_ = 0, ftrims_ = 0;
  Navdata packet_;
  std::vector<std::uint8_t> tx_buffer_;
  std::mt19937 wind_rng_;
  Eigen::Vector3d wind_W_ = Eigen::Vector3d::Zero();
  LinkImpairments link_;
  Clock::time_point last_due_{};  // commands keep their order under jitter
};

}  // namespace ardrone
}  // namespace pf_tracker
