// The client side of the AR.Drone 2.0 protocol (what ardrone_autonomy's ARDroneTool does), no ROS:
// navdata subscription and re-subscription, leaving bootstrap, the multiconfig ids read from the TCP
// 5559 dump and sent as AT*CONFIG_IDS before every CONFIG, CAT_COMMON keys before the limits, CONFIG
// + ACK handshakes (a CONFIG only under a clear ACK bit, CTRL 5 repeated until it clears), the dump
// read back and compared, REF + PCMD every command period from its own I/O thread, a new velocity
// command sent at once, hover when the command is stale or invalid, emergency toggling, COMWDG
// answers (and the navdata sequence reset on the com-watchdog bit), START dropped when the drone
// reboots, link state and counters.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "pf_tracker/core/ardrone/ardrone_udp.hpp"
#include "pf_tracker/core/ardrone/at_command.hpp"
#include "pf_tracker/core/ardrone/navdata.hpp"

namespace pf_tracker {
namespace ardrone {

struct ArdroneLinkConfig {
  std::string drone_ip = "192.168.1.1";
  std::uint16_t navdata_port = kNavdataPort;
  std::uint16_t at_port = kAtPort;
  std::uint16_t control_port = kControlPort;  ///< TCP configuration dump (multiconfig ids, read-back)
  double config_dump_timeout_s = 1.5;  ///< give up reading the dump after this long [s]
  double command_period_s = 0.02;     ///< REF + PCMD at least this often [s], (0, 0.03]
  double cmd_vel_timeout_s = 0.3;     ///< an older command is replaced by hover [s], > 0
  double navdata_timeout_s = 0.5;     ///< silent navdata this long: link lost, re-subscribe [s]
  double config_ack_timeout_s = 0.5;  ///< resend a CONFIG whose ACK did not come [s]
  double reset_hold_s = 1.0;          ///< longest time SELECT is held for an emergency toggle [s]
  bool navdata_demo = false;          ///< true: demo set ~15 Hz; false: all options ~200 Hz
  // Firmware configuration pushed after the handshake (ardrone_autonomy parameter units).
  double euler_angle_max_rad = 0.21;  ///< (0, 0.52]
  double control_vz_max_mmps = 700;   ///< [200, 2000]
  double control_yaw_radps = 1.75;    ///< [0.7, 6.11]
  double altitude_max_mm = 3000;      ///< [500, 10000]
  bool outdoor = false;
  bool flight_without_shell = false;
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

enum class LinkState : std::uint8_t {
  kSubscribing,  ///< no navdata yet; subscription datagrams being sent
  kConfiguring,  ///< navdata flowing; CONFIG handshakes in progress
  kConnected,    ///< configured, navdata flowing
  kLost,         ///< navdata silent for navdata_timeout_s; re-subscribing
};
const char* linkStateName(LinkState s);

/// Parses the 5559 configuration dump (`section:key = value` lines, NUL-terminated) into a map.
std::map<std::string, std::string> parseConfigDump(const std::string& dump);
/// True when the drone's `actual` value is what `asked` requested (numbers compared to 1e-4
/// relative, booleans case-insensitively, anything else exactly).
bool configValueMatches(const std::string& asked, const std::string& actual);

/// geometry_msgs/Twist content, ardrone_autonomy semantics (fractions of the firmware limits).
struct VelocityCommand {
  double linear_x = 0, linear_y = 0, linear_z = 0, angular_x = 0, angular_y = 0, angular_z = 0;
};

struct PcmdArgs {
  int flag = 0;  ///< 0: the drone's own hover
  float roll = 0.f, pitch = 0.f, gaz = 0.f, yaw = 0.f;
};

/// ardrone_autonomy's mapping: roll = -linear.y, pitch = -linear.x, gaz = linear.z,
/// yaw = -angular.z, each clamped to [-1, 1]; flag 0 when all six |v| < 1e-6.
/// Throws std::invalid_argument naming the first non-finite component ("cmd_vel.linear.x ...").
PcmdArgs pcmdFromVelocity(const VelocityCommand& v);

struct LinkStats {
  LinkState state = LinkState::kSubscribing;
  bool have_navdata = false;
  std::uint32_t drone_state = 0;         ///< last accepted navdata state word
  std::uint16_t control_state = 0;       ///< last demo ctrl_state major
  std::uint32_t battery_percent = 0;
  double navdata_rate_hz = 0;            ///< accepted packets over the last second
  double navdata_age_s = -1;             ///< since the last accepted packet; -1 = never
  std::uint64_t navdata_accepted = 0, navdata_rejected = 0, navdata_out_of_order = 0;
  std::string last_navdata_error;
  std::uint64_t at_datagrams_sent = 0, subscriptions_sent = 0, config_timeouts = 0;
  std::uint64_t commands_rejected = 0;   ///< invalid cmd_vel (NaN/Inf)
  std::string last_command_error;
  bool command_stale = true;             ///< hover because cmd_vel is older than the timeout
  std::size_t configs_pending = 0;
  std::uint64_t ack_clears_sent = 0;     ///< AT*CTRL=..,5,0 sent (repeated until the ACK bit clears)
  std::string multiconfig_ids;           ///< "session/profile/application" read from the dump, or ""
  std::string config_dump_error;         ///< why the dump could not be read (then: no ids, no check)
  bool config_verified = false;          ///< the dump was read back after the push
  std::vector<std::string> config_mismatches;  ///< "key: asked X, drone has Y"
  std::uint64_t drone_reboots = 0;       ///< bootstrap seen again after configuration
  /// control:euler_angle_max as last read back from the drone's dump after a push (0: not yet) [rad].
  double euler_angle_max_rad = 0.0;
  /// Navdata datagrams from another address or port than the drone's 5554: ignored, counted.
  std::uint64_t navdata_foreign = 0;
  std::string last_foreign_source;       ///< "ip:port" of the last one
  /// The drone's START bit disagreed with this driver's takeoff request for longer than the command
  /// round trip: someone else commands the drone (it obeys any client on its network).
  std::uint64_t foreign_commands = 0;
  std::string last_foreign_command;
};

/// Diagnostics summary of a link: level 0 OK, 1 WARN, 2 ERROR (diagnostic_msgs levels), a one-line
/// summary and key/value details. expected_rate_hz: 15 (demo) or 200 (full navdata).
struct LinkHealth {
  int level = 0;
  std::string summary;
  std::vector<std::pair<std::string, std::string>> values;
};
LinkHealth assessLink(const LinkStats& stats, double expected_rate_hz);

class ArdroneLink {
 public:
  using Clock = std::chrono::steady_clock;
  /// Called from the I/O thread for every accepted packet that has a demo option.
  using NavdataCallback = std::function<void(const Navdata&, const AutonomyNavdata&)>;

  /// Validates `config` (std::invalid_argument) and opens the sockets (std::runtime_error).
  ArdroneLink(const ArdroneLinkConfig& config, NavdataCallback callback);
  /// Stops and joins the I/O thread.
  ~ArdroneLink();
  ArdroneLink(const ArdroneLink&) = delete;
  ArdroneLink& operator=(const ArdroneLink&) = delete;

  void start();
  void stop();

  /// Stores a new cmd_vel and wakes the I/O thread to send it at once. An invalid command switches
  /// to hover immediately, is counted, does not refresh the command timeout, and returns false with
  /// the reason in `error` (if given). Never blocks on I/O.
  bool setCommand(const VelocityCommand& v, std::string* error = nullptr);
  void takeoff();
  void land();
  /// Toggles emergency: SELECT held until the drone's emergency bit changes (or reset_hold_s).
  /// Also drops START so that leaving emergency does not take off again.
  void reset();
  void flatTrim();
  /// Change control:euler_angle_max in flight (the controller asks after an identification flight):
  /// pushed with the ACK handshake once the running configuration is done, then read back from the
  /// drone's dump (LinkStats::euler_angle_max_rad). Returns false with the reason for a value outside
  /// (0, 0.52] rad; a later request replaces one not yet sent.
  bool requestTiltLimit(double euler_angle_max_rad, std::string* error = nullptr);
  /// Throws std::invalid_argument for an id/frequency/duration out of range.
  void ledAnimation(int animation, float freq_hz, int duration_s);
  /// Flight animation 0..19 via CONFIG control:flight_anim; duration 0 = the SDK default.
  void flightAnimation(int animation, int duration_ms);

  LinkStats stats() const;
  const ArdroneLinkConfig& config() const { return config_; }
  /// The local port navdata arrives on (the drone answers the subscription's source).
  std::uint16_t navdataLocalPort() const { return navdata_socket_.localEndpoint().port; }

 private:
  void run();
  void receiveNavdata(Clock::time_point now);
  void handlePacket(const Navdata& n, Clock::time_point now);
  void watchStartBit(const Navdata& n, Clock::time_point now);
  void housekeeping(Clock::time_point now);
  void sendControl(Clock::time_point now);
  void queueConfiguration();
  void queueRemainingConfiguration();
  void startDumpRead(Clock::time_point now);
  void serviceDumpRead(Clock::time_point now);
  void finishDumpRead(bool ok, Clock::time_point now);
  void restartConfiguration();
  void subscribe(Clock::time_point now);

  ArdroneLinkConfig config_;
  NavdataCallback callback_;
  Endpoint navdata_ep_, at_ep_;
  UdpSocket navdata_socket_, at_socket_;
  WakeEvent wake_;
  std::thread thread_;
  std::atomic<bool> running_{false};

  mutable std::mutex mutex_;  // guards everything below shared with the callers
  PcmdArgs command_;
  Clock::time_point command_stamp_{};
  bool have_command_ = false;
  bool takeoff_ = false;
  bool reset_requested_ = false;
  struct OneShot { enum Kind { kFtrim, kLed, kAnim } kind; int a, c; float b; };
  std::deque<OneShot> one_shot_queue_;
  LinkStats stats_;

  // I/O thread only.
  AtEncoder encoder_;
  struct ConfigItem { std::string key, value; };
  std::deque<ConfigItem> configs_;
  std::vector<ConfigItem> pushed_;  // what was asked, for the read-back
  // Configuration phases: navdata_demo (leaves bootstrap), read the dump (multiconfig ids), push the
  // rest with AT*CONFIG_IDS before each CONFIG, read the dump back and compare.
  enum class ConfigPhase { kDemo, kReadIds, kPush, kVerify, kDone } phase_ = ConfigPhase::kDemo;
  std::unique_ptr<TcpStream> dump_stream_;
  std::string dump_text_;
  bool dump_ctrl_pending_ = false;
  Clock::time_point dump_deadline_{}, dump_ctrl_sent_{};
  bool have_ids_ = false;
  std::string session_id_, profile_id_, application_id_;
  enum class AckPhase { kIdle, kWaitAckSet, kWaitAckClear } ack_phase_ = AckPhase::kIdle;
  Clock::time_point ack_deadline_{};
  bool send_config_now_ = false, send_ack_now_ = false, ack_wanted_ = false;
  bool configured_once_ = false;
  double tilt_request_rad_ = 0.0;  // requestTiltLimit's value not yet queued (0: none); under mutex_
  bool reset_active_ = false, reset_start_emergency_ = false;
  // START-bit watch (a second client): since when the drone's START bit disagrees with takeoff_.
  Clock::time_point start_mismatch_since_{};
  bool start_mismatch_ = false, start_mismatch_reported_ = false;
  Clock::time_point reset_deadline_{};
  Clock::time_point last_navdata_{}, last_subscribe_{}, rate_window_start_{};
  std::uint64_t rate_window_count_ = 0;
  bool navdata_seen_ = false;
  std::uint32_t drone_state_ = 0;
  std::uint32_t last_sequence_ = 0;
  std::vector<std::uint8_t> rx_buffer_;
  Navdata packet_;
};

}  // namespace ardrone
}  // namespace pf_tracker
