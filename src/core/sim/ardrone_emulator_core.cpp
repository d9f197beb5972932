#include "pf_tracker/core/sim/ardrone_emulator_core.hpp"

#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "pf_tracker/core/control/frames.hpp"
#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace ardrone {

namespace {
constexpr double kRadToMdeg = 180000.0 / M_PI;
constexpr double kGravity = 9.80665;
constexpr double kIdleDrainFraction = 0.05;  // battery drain with motors off, relative to flight
constexpr double kTakeoffGain = 2.5;          // climb fraction per metre below the target [1/m]
constexpr double kTakeoffTolerance_m = 0.05;
constexpr double kTakeoffSettledSpeed_mps = 0.1;
constexpr double kLandedTolerance_m = 0.01;
constexpr std::uint8_t kHoverPwm = 170;

double secondsBetween(EmulatedDrone::Clock::time_point a, EmulatedDrone::Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
EmulatedDrone::Clock::duration fromSeconds(double s) {
  return std::chrono::duration_cast<EmulatedDrone::Clock::duration>(std::chrono::duration<double>(s));
}
std::string numberText(double v) {
  std::ostringstream o;
  o.precision(9);
  o << v;
  return o.str();
}
bool parseBool(const std::string& v) { return v == "TRUE" || v == "true" || v == "1"; }
bool parseNumber(const std::string& v, double& out) {
  try {
    std::size_t used = 0;
    out = std::stod(v, &used);
    return used == v.size() && std::isfinite(out);
  } catch (const std::exception&) {
    return false;
  }
}
// Configuration key categories (ARDroneLib config_keys.h): CAT_USER / CAT_APPLI / CAT_SESSION keys
// are ignored without the session's CONFIG_IDS once a multiconfig session exists; CAT_COMMON keys
// (navdata_demo, outdoor, flight_without_shell, altitude_max, ...) always apply.
bool multiconfigKey(const std::string& key) {
  static const char* const kKeys[] = {"control:euler_angle_max", "control:control_vz_max", "control:control_yaw",
                                      "control:indoor_euler_angle_max", "control:indoor_control_vz_max",
                                      "control:indoor_control_yaw", "control:outdoor_euler_angle_max",
                                      "control:outdoor_control_vz_max", "control:outdoor_control_yaw",
                                      "general:navdata_options", "video:video_channel", "video:bitrate_ctrl_mode"};
  for (const char* k : kKeys) {
    if (key == k) return true;
  }
  return false;
}

// The firmware's limit sets loaded by control:outdoor (ARDRONE_PROTOCOL.md section 3 / 7).
DroneLimits indoorDefaults(const DroneLimits& configured) { return configured; }
DroneLimits outdoorDefaults() {
  DroneLimits l;
  l.euler_angle_max_rad = 0.349;
  l.control_vz_max_mps = 1.0;
  l.control_yaw_radps = 3.49;
  return l;
}

// A synthetic PaVE frame (node-ar-drone PaVEParser layout, 64-byte header) around a tiny H.264
// Annex-B access unit: SPS, PPS and one IDR slice of a 16x16 picture coded as a single I_PCM
// macroblock (mid-grey), so a decoder gets a real frame.
std::vector<std::uint8_t> h264GreyFrame();
std::vector<std::uint8_t> paveFrame(std::uint32_t frame_number, std::uint32_t timestamp_ms,
                                    const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> f(64, 0);
  auto put16 = [&](std::size_t at, std::uint16_t v) { std::memcpy(&f[at], &v, 2); };
  auto put32 = [&](std::size_t at, std::uint32_t v) { std::memcpy(&f[at], &v, 4); };
  f[0] = 'P'; f[1] = 'a'; f[2] = 'V'; f[3] = 'E';
  f[4] = 3;                 // version
  f[5] = 4;                 // video codec: H264
  put16(6, 64);             // header size
  put32(8, static_cast<std::uint32_t>(payload.size()));
  put16(12, 16); put16(14, 16);   // encoded width, height
  put16(16, 16); put16(18, 16);   // display width, height
  put32(20, frame_number);
  put32(24, timestamp_ms);
  f[28] = 1;                // total chunks
  f[29] = 0;                // chunk index
  f[30] = 1;                // frame type: IDR
  f[31] = 0;                // control
  put16(40, 0);             // stream id (byte positions 32..39 left 0)
  f[42] = 1;                // total slices
  f[43] = 0;                // slice index
  put32(48, static_cast<std::uint32_t>(payload.size()));  // advertised size
  f.insert(f.end(), payload.begin(), payload.end());
  return f;
}

// Bit writer for the H.264 headers (Exp-Golomb codes).
struct Bits {
  std::vector<std::uint8_t> out;
  int used = 8;
  void bit(unsigned b) {
    if (used == 8) { out.push_back(0); used = 0; }
    if (b) out.back() |= static_cast<std::uint8_t>(0x80u >> used);
    ++used;
  }
  void bits(unsigned v, int n) { for (int i = n - 1; i >= 0; --i) bit((v >> i) & 1u); }
  void ue(unsigned v) {
    const unsigned x = v + 1;
    int len = 0;
    while ((x >> len) > 1) ++len;
    bits(0, len);
    bits(x, len + 1);
  }
  void se(int v) { ue(v > 0 ? static_cast<unsigned>(2 * v - 1) : static_cast<unsigned>(-2 * v)); }
  void align() { while (used != 8) bit(0); }
  void trailing() { bit(1); align(); }
};
void appendNal(std::vector<std::uint8_t>& au, std::uint8_t header, const std::vector<std::uint8_t>& rbsp) {
  au.insert(au.end(), {0, 0, 0, 1, header});
  int zeros = 0;
  for (std::uint8_t b : rbsp) {
    if (zeros >= 2 && b <= 3) { au.push_back(3); zeros = 0; }  // emulation prevention
    au.push_back(b);
    zeros = b == 0 ? zeros + 1 : 0;
  }
}
std::vector<std::uint8_t> h264GreyFrame() {
  std::vector<std::uint8_t> au;
  Bits sps;  // baseline profile 66, level 3.0, 16x16
  sps.bits(66, 8); sps.bits(0xC0, 8); sps.bits(30, 8);
  sps.ue(0);          // seq_parameter_set_id
  sps.ue(0);          // log2_max_frame_num - 4
  sps.ue(2);          // pic_order_cnt_type 2
  sps.ue(1);          // max_num_ref_frames
  sps.bit(0);         // gaps_in_frame_num_allowed
  sps.ue(0);          // pic_width_in_mbs - 1
  sps.ue(0);          // pic_height_in_map_units - 1
  sps.bit(1);         // frame_mbs_only
  sps.bit(1);         // direct_8x8_inference
  sps.bit(0);         // frame_cropping
  sps.bit(0);         // vui_parameters_present
  sps.trailing();
  appendNal(au, 0x67, sps.out);
  Bits pps;
  pps.ue(0); pps.ue(0);  // pps id, sps id
  pps.bit(0);            // entropy_coding_mode (CAVLC)
  pps.bit(0);            // bottom_field_pic_order_in_frame_present
  pps.ue(0);             // num_slice_groups - 1
  pps.ue(0); pps.ue(0);  // num_ref_idx_l0/l1_default_active - 1
  pps.bit(0); pps.bits(0, 2);  // weighted_pred, weighted_bipred_idc
  pps.se(0); pps.se(0); pps.se(0);  // pic_init_qp - 26, pic_init_qs - 26, chroma_qp_index_offset
  pps.bit(1);            // deblocking_filter_control_present
  pps.bit(0);            // constrained_intra_pred
  pps.bit(0);            // redundant_pic_cnt_present
  pps.trailing();
  appendNal(au, 0x68, pps.out);
  Bits slice;
  slice.ue(0);           // first_mb_in_slice
  slice.ue(7);           // slice_type I (all slices I)
  slice.ue(0);           // pic_parameter_set_id
  slice.bits(0, 4);      // frame_num (log2_max_frame_num = 4)
  slice.ue(0);           // idr_pic_id
  slice.bit(0);          // no_output_of_prior_pics
  slice.bit(0);          // long_term_reference_flag
  slice.se(0);           // slice_qp_delta
  slice.ue(1);           // disable_deblocking_filter_idc = 1 (off)
  slice.ue(25);          // mb_type I_PCM
  slice.align();         // pcm_alignment_zero_bits
  for (int i = 0; i < 256 + 128; ++i) slice.bits(128, 8);  // luma 16x16 + 2 chroma 8x8, mid-grey
  slice.trailing();
  appendNal(au, 0x65, slice.out);
  return au;
}
}  // namespace

FirmwareProfile firmwareProfile(const std::string& name) {
  FirmwareProfile p;
  p.name = name;
  p.version = "2.4.8";
  if (name == "2.4.8") return p;
  if (name == "2.4.8-grown") {
    p.option_sizes[kTagPwm] = 92;
    p.option_sizes[kTagMagneto] = 83;
    p.option_sizes[kTagWindSpeed] = 64;
    return p;
  }
  if (name == "2.3.3-sdk") {
    p.version = "2.3.3";
    p.option_sizes[kTagMagneto] = 83;
    p.option_sizes[kTagZimmu3000] = 12;
    return p;
  }
  std::string names;
  for (const auto& n : firmwareProfileNames()) names += (names.empty() ? "" : ", ") + n;
  throw std::invalid_argument("firmware_profile '" + name + "' is unknown; known: " + names);
}

std::vector<std::string> firmwareProfileNames() { return {"2.4.8", "2.4.8-grown", "2.3.3-sdk"}; }

void EmulatedDroneConfig::validate() const {
  if (name.empty()) throw std::invalid_argument("emulated drone name must not be empty");
  Endpoint::parse(ip, at_port, ("emulated drone '" + name + "' ip").c_str());
  requireFinite("start_position_W", start_position_W);
  requireFinite("start_yaw", start_yaw_rad);
  requireInRange("command_latency", command_latency_s, 0.0, 2.0);
  requireInRange("takeoff_altitude", takeoff_altitude_m, 0.1, 5.0);
  requirePositive("landing_speed", landing_speed_mps);
  requirePositive("com_watchdog", com_watchdog_s);
  requirePositive("com_lost", com_lost_s);
  requireInRange("battery_start", battery_start_percent, 0.0, 100.0);
  requirePositive("battery_flight_minutes", battery_flight_minutes);
  requireInRange("vbat_low_percent", vbat_low_percent, 0.0, 100.0);
  requireInRange("demo_rate", demo_rate_hz, 1.0, 1000.0);
  requireInRange("full_rate", full_rate_hz, 1.0, 1000.0);
  requireInRange("physics_rate", physics_rate_hz, 20.0, 2000.0);
  requireInRange("wind_gust", wind_gust_mps2, 0.0, 10.0);
  requirePositive("wind_gust_time_constant", wind_gust_time_constant_s);
  firmwareProfile(firmware_profile);  // throws naming the unknown profile
  requireInRange("navdata_stop", navdata_stop_s, 0.1, 60.0);
  for (const std::string* id : {&existing_session.session, &existing_session.profile, &existing_session.application}) {
    if (id->size() != 8 || id->find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
      throw std::invalid_argument("existing_session ids must be 8 hex digits, got '" + *id + "'");
    }
  }
  dynamics.validate();
  limits.validate();
  link.validate();
}

EmulatedDrone::EmulatedDrone(const EmulatedDroneConfig& config)
    : config_(config),
      dynamics_([&] {
        config.validate();
        DynamicsParams p = config.dynamics;
        p.ground_height_m = config.start_position_W.z();
        return p;
      }(), config.limits),
      limits_(config.limits),
      link_(config.link) {
  // client_navdata_port mode: leave 5554 to the client (see the config); ephemeral source port.
  navdata_socket_.bind(Endpoint::parse(config_.ip, config_.client_navdata_port != 0 ? 0 : config_.navdata_port));
  at_socket_.bind(Endpoint::parse(config_.ip, config_.at_port));
  tcp_ = std::make_unique<TcpListener>(Endpoint::parse(config_.ip, config_.control_port));
  profile_ = firmwareProfile(config_.firmware_profile);
  if (!config_.firmware_version.empty()) profile_.version = config_.firmware_version;
  const std::map<std::string, std::string> files{{"version.txt", profile_.version + "\n"}};
  ftp_ = std::make_unique<MiniFtpServer>(Endpoint::parse(config_.ip, config_.ftp_port), files);
  if (config_.ftp_port_alt != 0 && config_.ftp_port_alt != config_.ftp_port) {
    // Port 21 needs root (or CAP_NET_BIND_SERVICE): without it the drone still runs, FTP on 5551 only.
    try {
      ftp_alt_ = std::make_unique<MiniFtpServer>(Endpoint::parse(config_.ip, config_.ftp_port_alt), files);
    } catch (const std::runtime_error& e) {
      warnings_.push_back(std::string("second FTP port not served: ") + e.what());
    }
  }
  if (config_.video_port != 0) video_ = std::make_unique<TcpListener>(Endpoint::parse(config_.ip, config_.video_port));
  indoor_limits_ = indoorDefaults(config_.limits);
  outdoor_limits_ = outdoorDefaults();
  ids_ = config_.existing_session;
  DynamicsState s;
  s.position_W = config_.start_position_W;
  s.yaw_rad = config_.start_yaw_rad;
  dynamics_.reset(s);
  ground_z_m_ = config_.start_position_W.z();
  battery_percent_ = config_.battery_start_percent;
  settings_ = {{"general:num_version_soft", profile_.version},
               {"custom:session_id", ids_.session},
               {"custom:profile_id", ids_.profile},
               {"custom:application_id", ids_.application},
               {"general:ardrone_name", config_.name},
               {"general:navdata_demo", "FALSE"},
               {"general:navdata_options", std::to_string(kDemoOptionsMask)},
               {"general:com_watchdog", "2"},
               {"control:euler_angle_max", numberText(limits_.euler_angle_max_rad)},
               {"control:control_vz_max", numberText(limits_.control_vz_max_mps * 1000.0)},
               {"control:control_yaw", numberText(limits_.control_yaw_radps)},
               {"control:altitude_max", "3000"},
               {"control:indoor_euler_angle_max", numberText(indoor_limits_.euler_angle_max_rad)},
               {"control:indoor_control_vz_max", numberText(indoor_limits_.control_vz_max_mps * 1000.0)},
               {"control:indoor_control_yaw", numberText(indoor_limits_.control_yaw_radps)},
               {"control:outdoor_euler_angle_max", numberText(outdoor_limits_.euler_angle_max_rad)},
               {"control:outdoor_control_vz_max", numberText(outdoor_limits_.control_vz_max_mps * 1000.0)},
               {"control:outdoor_control_yaw", numberText(outdoor_limits_.control_yaw_radps)},
               {"control:altitude_min", "50"},
               {"control:outdoor", "FALSE"},
               {"control:flight_without_shell", "FALSE"},
               {"control:flight_anim", "0,0"},
               {"leds:leds_anim", "0,0,0"}};
  tx_buffer_.reserve(kNavdataMaxSize);
  wind_rng_.seed(config_.wind_seed);
}

EmulatedDrone::~EmulatedDrone() { stop(); }

void EmulatedDrone::start() {
  if (running_.exchange(true)) return;
  thread_ = std::thread([this] { run(); });
}

void EmulatedDrone::stop() {
  if (!running_.exchange(false)) return;
  wake_.notify();
  if (thread_.joinable()) thread_.join();
}

std::string EmulatedDrone::configDump() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return configDumpLocked();
}

std::string EmulatedDrone::configDumpLocked() const {
  std::string dump;
  for (const auto& kv : settings_) dump += kv.first + " = " + kv.second + "\n";
  return dump;
}

EmulatorSnapshot EmulatedDrone::snapshot() const {
  std::lock_guard<std::mutex> lock(mutex_);
  const auto now = Clock::now();
  EmulatorSnapshot s;
  s.dynamics = dynamics_.state();
  s.drone_state = stateWord();
  s.control_state = control_;
  s.battery_percent = battery_percent_;
  s.subscribed = subscriber_.valid();
  s.pcmd_progressive = rx_progressive_;
  s.pcmd_roll = rx_roll_;
  s.pcmd_pitch = rx_pitch_;
  s.pcmd_gaz = rx_gaz_;
  s.pcmd_yaw = rx_yaw_;
  s.pcmd_age_s = rx_pcmd_seen_ ? secondsBetween(rx_pcmd_time_, now) : -1.0;
  s.hover_since_s = rx_pcmd_seen_ && !rx_progressive_ ? secondsBetween(rx_hover_since_, now) : -1.0;
  s.watchdog_hold = watchdog_hold_;
  s.last_ref = last_ref_;
  s.at_accepted = decoder_.stats().accepted;
  s.at_rejected = decoder_.stats().totalRejected();
  s.navdata_sent = navdata_sent_;
  s.configs_applied = configs_applied_;
  s.ftrims = ftrims_;
  s.configs_ignored = configs_ignored_;
  s.video_frames_sent = video_frames_sent_;
  s.altitude_max_m = altitude_max_m_;
  s.limits = limits_;
  return s;
}

bool EmulatedDrone::airborne() const {
  return control_ == ControlState::kTakingOff || control_ == ControlState::kHovering ||
         control_ == ControlState::kFlying || control_ == ControlState::kLanding;
}

std::uint32_t EmulatedDrone::stateWord() const {
  std::uint32_t s = stateMask(kStateCameraReady) | stateMask(kStatePicVersionOk) |
                    stateMask(kStateAtCodecThreadOn) | stateMask(kStateNavdataThreadOn) |
                    stateMask(kStateVideoThreadOn) | stateMask(kStateAcquisitionThreadOn);
  if (airborne()) s |= stateMask(kStateFlying) | stateMask(kStateAltitudeControl);
  if (start_level_) s |= stateMask(kStateUserStart);
  if (ack_) s |= stateMask(kStateCommandAck);
  if (demo_) s |= stateMask(kStateNavdataDemo);
  if (bootstrap_) s |= stateMask(kStateNavdataBootstrap);
  if (com_lost_bit_) s |= stateMask(kStateComLost);
  if (battery_percent_ < config_.vbat_low_percent) s |= stateMask(kStateVbatLow);
  if (com_watchdog_bit_) s |= stateMask(kStateComWatchdog);
  if (emergency_) s |= stateMask(kStateEmergency);
  return s;
}

void EmulatedDrone::run() {
  const auto physics_period = fromSeconds(1.0 / config_.physics_rate_hz);
  {
    std::lock_guard<std::mutex> lock(mutex_);
    start_time_ = Clock::now();
    last_command_ = start_time_;
    next_navdata_ = start_time_;
  }
  auto last_step = Clock::now();
  auto next_step = last_step + physics_period;
  while (running_.load()) {
    const auto now0 = Clock::now();
    const auto deadline = subscriber_.valid() ? std::min(next_step, next_navdata_) : next_step;
    const int timeout_ms = static_cast<int>(std::max<long>(
        0, std::chrono::duration_cast<std::chrono::milliseconds>(deadline - now0).count()));
    const int fds[7] = {at_socket_.fd(), navdata_socket_.fd(), tcp_->fd(), wake_.fd(), ftp_->fd(),
                        ftp_alt_ ? ftp_alt_->fd() : -1, video_ ? video_->fd() : -1};
    bool readable[7] = {false, false, false, false, false, false, false};
    try {
      pollReadable(fds, readable, 7, std::min(timeout_ms, 20));  // <= 20 ms: FTP/video sessions are polled
    } catch (const std::exception&) {
    }
    if (readable[3]) wake_.drain();
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lock(mutex_);
    if (readable[0]) receiveCommands(now);
    if (readable[1]) receiveSubscriptions();
    serviceTcp();
    ftp_->service();  // cheap non-blocking poll of its sessions every loop (<= 5 ms)
    if (ftp_alt_) ftp_alt_->service();
    serviceVideo(now);
    if (now >= next_step) {
      const double dt = std::min(0.1, secondsBetween(last_step, now));
      if (dt > 0) step(now, dt);
      last_step = now;
      next_step = now + physics_period;
    }
    if (subscriber_.valid() && now >= next_navdata_) {
      sendNavdata(now);
      const double rate = bootstrap_ || demo_ ? config_.demo_rate_hz : config_.full_rate_hz;
      next_navdata_ += fromSeconds(1.0 / rate);
      if (next_navdata_ < now) next_navdata_ = now + fromSeconds(1.0 / rate);
    }
  }
}

void EmulatedDrone::receiveCommands(Clock::time_point now) {
  char buf[2048];
  std::vector<AtCommand> cmds;
  Endpoint from;
  for (int i = 0; i < 64; ++i) {
    long n = -1;
    try {
      n = at_socket_.receive(buf, sizeof buf, &from);
    } catch (const std::exception&) {
      return;
    }
    if (n < 0) return;
    if (link_.dropAt()) continue;  // lost on the way (Wi-Fi), never seen by the drone
    if (config_.client_navdata_port != 0) {
      // The AT sender is the navdata client (it cannot subscribe: its 5554 is its own socket).
      const Endpoint client{from.address, config_.client_navdata_port};
      if (subscriber_ != client) com_lost_bit_ = false;
      subscriber_ = client;
      last_subscription_ = now;
    }
    cmds.clear();
    // A datagram longer than the buffer was truncated by the kernel: MSG_TRUNC reports its real
    // size, which the decoder rejects as too long (> 1024).
    if (static_cast<std::size_t>(n) > sizeof buf) {
      decoder_.decode(std::string_view(buf, sizeof buf) , cmds);  // counted as too long
      continue;
    }
    // After a silence of com_lost_s the drone forgets the last sequence number: a client that
    // restarts (whatever number it starts at, node-ar-drone starts at 0) is obeyed again.
    if (secondsBetween(last_command_, now) > config_.com_lost_s && queue_.empty()) decoder_.resetSequence();
    decoder_.decode(std::string_view(buf, static_cast<std::size_t>(n)), cmds);
    for (auto& c : cmds) {
      // Configuration and control traffic is handled by the AT thread at once; only the flight
      // commands (REF, PCMD) go through the flight-control latency.
      if (c.type != AtType::kRef && c.type != AtType::kPcmd && c.type != AtType::kPcmdMag) {
        apply(c, now);
        continue;
      }
      if (c.type == AtType::kPcmd || c.type == AtType::kPcmdMag) {
        const bool progressive = (c.ints[0] & kPcmdFlagProgressive) != 0;
        if (!progressive && (rx_progressive_ || !rx_pcmd_seen_)) rx_hover_since_ = now;
        rx_progressive_ = progressive;
        rx_roll_ = atIntToFloat(c.ints[1]);
        rx_pitch_ = atIntToFloat(c.ints[2]);
        rx_gaz_ = atIntToFloat(c.ints[3]);
        rx_yaw_ = atIntToFloat(c.ints[4]);
        rx_pcmd_time_ = now;
        rx_pcmd_seen_ = true;
      }
      last_due_ = std::max(last_due_, now + fromSeconds(link_.commandDelay(config_.command_latency_s)));
      queue_.push_back({last_due_, std::move(c)});
    }
  }
}

void EmulatedDrone::receiveSubscriptions() {
  std::uint8_t buf[64];
  for (int i = 0; i < 16; ++i) {
    Endpoint from;
    long n = -1;
    try {
      n = navdata_socket_.receive(buf, sizeof buf, &from);
    } catch (const std::exception&) {
      return;
    }
    if (n < 0) return;
    // Any datagram is an idempotent (re)subscription: 01 00 00 00 (SDK), 01 (node-ar-drone), 02 ...
    subscriber_ = from;
    com_lost_bit_ = false;
    last_subscription_ = Clock::now();
  }
}

void EmulatedDrone::serviceTcp() {
  for (FileDescriptor c = tcp_->accept(); c.valid(); c = tcp_->accept()) tcp_clients_.push_back(std::move(c));
  char buf[512];
  for (auto it = tcp_clients_.begin(); it != tcp_clients_.end();) {
    const ssize_t n = ::recv(it->get(), buf, sizeof buf, MSG_DONTWAIT);
    if (n == 0 || (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK)) {
      it = tcp_clients_.erase(it);
      continue;
    }
    if (n > 0 && std::string(buf, static_cast<std::size_t>(n)).find("AT*CTRL") != std::string::npos) {
      dump_requested_ = true;  // some clients send the CTRL 4 on the TCP socket itself
    }
    ++it;
  }
  if (dump_requested_ && !tcp_clients_.empty()) {
    std::string dump = configDumpLocked();  // the thread holds mutex_ here
    dump.push_back('\0');
    for (auto& c : tcp_clients_) {
      [[maybe_unused]] const ssize_t n = ::send(c.get(), dump.data(), dump.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    }
    dump_requested_ = false;
  }
}

void EmulatedDrone::applyConfig(const std::string& key, const std::string& value) {
  // Multiconfig: once a session exists, CAT_USER / CAT_APPLI / CAT_SESSION keys apply only with
  // the session's ids in the CONFIG_IDS just before (ardrone_autonomy #24, node-ar-drone #103). The
  // drone still sets the ACK bit: the key is silently ignored, as the real drone does.
  const bool had_ids = pending_ids_valid_;
  pending_ids_valid_ = false;  // a CONFIG_IDS covers the one CONFIG that follows it
  const bool ids_match = had_ids && pending_ids_.session == ids_.session && pending_ids_.profile == ids_.profile &&
                         pending_ids_.application == ids_.application;
  const bool id_key = key == "custom:session_id" || key == "custom:profile_id" || key == "custom:application_id";
  if (ids_.active() && (multiconfigKey(key) || id_key) && !ids_match) {
    // Opening / switching a session is CONFIG_IDS naming the new ids + CONFIG custom:<x>_id = new id.
    const std::string& announced = key == "custom:session_id"   ? pending_ids_.session
                                   : key == "custom:profile_id" ? pending_ids_.profile
                                                                : pending_ids_.application;
    if (!(id_key && had_ids && announced == value)) {
      ++configs_ignored_;
      return;
    }
  }
  double v = 0.0;
  if (id_key) {
    // "-all" (delete every profile) and other non-id values are not modelled.
    if (value.size() != 8 || value.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) return;
    if (key == "custom:session_id") ids_.session = value;
    else if (key == "custom:profile_id") ids_.profile = value;
    else ids_.application = value;
  } else if (key == "general:navdata_demo") {
    demo_ = parseBool(value);
    bootstrap_ = false;  // any navdata_demo CONFIG leaves bootstrap mode
    options_mask_ = demo_ ? kDemoOptionsMask : kAllOptionsMask;
  } else if (key == "general:navdata_options") {
    if (!parseNumber(value, v) || v < 0 || v > 0xFFFFFFFF) return;
    options_mask_ = static_cast<std::uint32_t>(v) & kAllOptionsMask;
  } else if (key == "control:euler_angle_max") {
    if (!parseNumber(value, v) || v <= 0 || v > 0.52) return;
    limits_.euler_angle_max_rad = v;
    (outdoor_ ? outdoor_limits_ : indoor_limits_).euler_angle_max_rad = v;
    settings_[outdoor_ ? "control:outdoor_euler_angle_max" : "control:indoor_euler_angle_max"] = value;
  } else if (key == "control:control_vz_max") {
    if (!parseNumber(value, v) || v < 200 || v > 2000) return;
    limits_.control_vz_max_mps = v / 1000.0;
    (outdoor_ ? outdoor_limits_ : indoor_limits_).control_vz_max_mps = v / 1000.0;
    settings_[outdoor_ ? "control:outdoor_control_vz_max" : "control:indoor_control_vz_max"] = value;
  } else if (key == "control:control_yaw") {
    if (!parseNumber(value, v) || v < 0.7 || v > 6.11) return;
    limits_.control_yaw_radps = v;
    (outdoor_ ? outdoor_limits_ : indoor_limits_).control_yaw_radps = v;
    settings_[outdoor_ ? "control:outdoor_control_yaw" : "control:indoor_control_yaw"] = value;
  } else if (key == "control:outdoor") {
    const bool outdoor = parseBool(value);
    if (outdoor != outdoor_) {
      // The firmware loads the indoor_* or outdoor_* set, overwriting the active limits.
      outdoor_ = outdoor;
      limits_ = outdoor_ ? outdoor_limits_ : indoor_limits_;
      settings_["control:euler_angle_max"] = numberText(limits_.euler_angle_max_rad);
      settings_["control:control_vz_max"] = numberText(limits_.control_vz_max_mps * 1000.0);
      settings_["control:control_yaw"] = numberText(limits_.control_yaw_radps);
    }
    settings_[key] = outdoor ? "TRUE" : "FALSE";
    ++configs_applied_;
    rebuildDynamics();
    return;
  } else if (key == "control:altitude_max") {
    if (!parseNumber(value, v) || v < 500 || v > 10000) return;
    altitude_max_m_ = v >= 10000 ? std::numeric_limits<double>::infinity() : v / 1000.0;
  } else if (key == "control:flight_without_shell") {
    settings_[key] = parseBool(value) ? "TRUE" : "FALSE";
    ++configs_applied_;
    return;
  }
  settings_[key] = value;
  ++configs_applied_;
  rebuildDynamics();
}

void EmulatedDrone::rebuildDynamics() {
  // The dynamics object holds its own copy of the limits: rebuild it keeping the state.
  const DynamicsState s = dynamics_.state();
  const bool hover = dynamics_.hovering();
  DynamicsParams p = config_.dynamics;
  p.ground_height_m = ground_z_m_;
  dynamics_ = DroneDynamics(p, limits_);
  dynamics_.reset(s);
  if (!hover && pcmd_progressive_) dynamics_.setCommand(pcmd_fractions_);
}

void EmulatedDrone::serviceVideo(Clock::time_point now) {
  if (!video_) return;
  for (FileDescriptor c = video_->accept(); c.valid(); c = video_->accept()) video_clients_.push_back(std::move(c));
  if (video_clients_.empty() || now < next_video_frame_) return;
  // One synthetic IDR frame at 15 fps to every connected client (a stalled client is dropped).
  static const std::vector<std::uint8_t> kPayload = h264GreyFrame();
  const std::vector<std::uint8_t> frame =
      paveFrame(video_frame_number_++, static_cast<std::uint32_t>(secondsBetween(start_time_, now) * 1000.0), kPayload);
  for (auto it = video_clients_.begin(); it != video_clients_.end();) {
    char sink[256];
    const ssize_t r = ::recv(it->get(), sink, sizeof sink, MSG_DONTWAIT);  // clients may send a wake-up byte
    const ssize_t n = ::send(it->get(), frame.data(), frame.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (r == 0 || n != static_cast<ssize_t>(frame.size())) {
      it = video_clients_.erase(it);
      continue;
    }
    ++video_frames_sent_;
    ++it;
  }
  next_video_frame_ = now + fromSeconds(1.0 / 15.0);
}

void EmulatedDrone::apply(const AtCommand& c, Clock::time_point now) {
  last_command_ = now;
  watchdog_hold_ = false;
  com_lost_bit_ = false;
  switch (c.type) {
    case AtType::kRef: {
      const auto v = static_cast<std::uint32_t>(c.ints[0]);
      last_ref_ = v;
      const bool select = (v & kRefEmergencyBit) != 0;
      start_level_ = (v & kRefTakeoffBit) != 0;
      // SELECT toggles emergency on its 0 -> 1 edge. ARDRONE_PROTOCOL.md suggests "bit 8 = 1 clears"
      // as a level, but the SDK enters emergency by holding SELECT until it sees bit 31: with a
      // command latency a level rule would clear the emergency it has just entered. The edge fits
      // the SDK, node-ar-drone (sets bit 8 while it sees bit 31) and bare REF 256 alike.
      if (select && !select_prev_) {
        if (emergency_) {
          emergency_ = false;  // reset: leave emergency, motors stay off
          control_ = ControlState::kLanded;
        } else {
          emergency_ = true;  // cut the motors
          control_ = ControlState::kDefault;
        }
      }
      select_prev_ = select;
      if (!emergency_) {
        if (start_level_ && control_ == ControlState::kLanded && battery_percent_ > 0.0) {
          control_ = ControlState::kTakingOff;
        } else if (!start_level_ && (control_ == ControlState::kTakingOff || control_ == ControlState::kHovering ||
                                     control_ == ControlState::kFlying)) {
          control_ = ControlState::kLanding;
        }
      }
      break;
    }
    case AtType::kPcmd:
    case AtType::kPcmdMag: {
      const float roll = atIntToFloat(c.ints[1]), pitch = atIntToFloat(c.ints[2]);
      const float gaz = atIntToFloat(c.ints[3]), yaw = atIntToFloat(c.ints[4]);
      if (!std::isfinite(roll) || !std::isfinite(pitch) || !std::isfinite(gaz) || !std::isfinite(yaw)) {
        pcmd_progressive_ = false;  // a malformed command never moves the drone
        break;
      }
      pcmd_progressive_ = (c.ints[0] & kPcmdFlagProgressive) != 0;
      // Back to cmd_vel semantics (ARDRONE_PROTOCOL.md section 6): pitch = -x, roll = -y, yaw = -az.
      pcmd_fractions_.linear_x = -pitch;
      pcmd_fractions_.linear_y = -roll;
      pcmd_fractions_.linear_z = gaz;
      pcmd_fractions_.angular_z = -yaw;
      break;
    }
    case AtType::kConfig:
      applyConfig(c.strings[0], c.strings[1]);
      ack_ = true;
      break;
    case AtType::kCtrl:
      if (c.ints[0] == kCtrlAck) {
        ack_ = false;
      } else if (c.ints[0] == kCtrlCfgGet || c.ints[0] == kCtrlCustomCfgGet) {
        dump_requested_ = true;
        ack_ = true;
      }
      break;
    case AtType::kComwdg:
      com_watchdog_bit_ = false;
      break;
    case AtType::kFtrim:
      if (control_ == ControlState::kLanded) ++ftrims_;
      break;
    case AtType::kLed:
      settings_["leds:leds_anim"] = std::to_string(c.ints[0]) + "," + std::to_string(c.ints[1]) + "," +
                                    std::to_string(c.ints[2]);
      break;
    case AtType::kAnim:
      settings_["control:flight_anim"] = std::to_string(c.ints[0]) + "," + std::to_string(c.ints[1]);
      break;
    case AtType::kConfigIds:
      pending_ids_ = {c.strings[0], c.strings[1], c.strings[2]};
      pending_ids_valid_ = true;
      break;
    default:
      break;  // CALIB and unknown commands are accepted and ignored
  }
}

void EmulatedDrone::step(Clock::time_point now, double dt) {
  while (!queue_.empty() && queue_.front().due <= now) {
    apply(queue_.front().command, now);
    queue_.pop_front();
  }
  const double silence = secondsBetween(last_command_, now);
  if (silence > config_.com_watchdog_s) {
    com_watchdog_bit_ = true;
    watchdog_hold_ = airborne();
  }
  if (silence > config_.com_lost_s) com_lost_bit_ = true;
  // The drone stops streaming navdata ~2 s after the last command (the client must re-subscribe);
  // a fresh subscription restarts the count so a client gets time to send its first command.
  if (subscriber_.valid() && secondsBetween(std::max(last_command_, last_subscription_), now) > config_.navdata_stop_s) {
    subscriber_ = Endpoint{};
  }

  DynamicsState s = dynamics_.state();
  const double height = s.position_W.z() - ground_z_m_;
  if (emergency_) {
    // Motors cut: free fall to the ground, then rest.
    if (height > 0.0 || s.velocity_W.norm() > 0.0) {
      s.velocity_W.z() -= kGravity * dt;
      s.position_W += s.velocity_W * dt;
      if (s.position_W.z() <= ground_z_m_) {
        s.position_W.z() = ground_z_m_;
        s.velocity_W.setZero();
      }
      s.roll_rad = s.pitch_rad = s.yaw_rate_radps = 0.0;
      dynamics_.reset(s);
    }
  } else if (control_ == ControlState::kLanded || control_ == ControlState::kDefault) {
    // On the ground nothing moves.
  } else {
    if (config_.wind_gust_mps2 > 0.0) {
      // Ornstein-Uhlenbeck gusts: stationary standard deviation wind_gust_mps2 per horizontal axis.
      std::normal_distribution<double> normal(0.0, 1.0);
      const double tau = config_.wind_gust_time_constant_s;
      const double kick = config_.wind_gust_mps2 * std::sqrt(2.0 * dt / tau);
      for (int axis = 0; axis < 2; ++axis) wind_W_[axis] += -wind_W_[axis] / tau * dt + kick * normal(wind_rng_);
      dynamics_.setDisturbance(wind_W_);
    }
    CommandFractions cmd;
    if (control_ == ControlState::kTakingOff) {
      // Climb with the vertical lag anticipated (stopping distance vz / k) so it does not overshoot.
      const double error_m = std::min(config_.takeoff_altitude_m, altitude_max_m_) - height;
      const double stopping_m = s.velocity_W.z() / config_.dynamics.vertical_rate_per_s;
      cmd.linear_z = std::clamp(kTakeoffGain * (error_m - stopping_m), 0.05, 1.0);
      dynamics_.setCommand(cmd);
      if (error_m < kTakeoffTolerance_m && std::abs(s.velocity_W.z()) < kTakeoffSettledSpeed_mps) {
        control_ = ControlState::kHovering;
        dynamics_.setHover();
      }
    } else if (control_ == ControlState::kLanding) {
      cmd.linear_z = -std::min(1.0, config_.landing_speed_mps / limits_.control_vz_max_mps);
      dynamics_.setCommand(cmd);
    } else if (watchdog_hold_ || !pcmd_progressive_ || pcmd_fractions_.isHover()) {
      dynamics_.setHover();
      control_ = ControlState::kHovering;
    } else {
      CommandFractions limited = pcmd_fractions_;
      // control:altitude_max: the firmware refuses to climb above it.
      // Like the takeoff climb: the climb fraction shrinks near the limit, the vertical lag anticipated.
      if (std::isfinite(altitude_max_m_) && limited.linear_z > 0.0) {
        const double stopping_m = s.velocity_W.z() / config_.dynamics.vertical_rate_per_s;
        limited.linear_z = std::min(limited.linear_z,
                                    std::max(0.0, kTakeoffGain * (altitude_max_m_ - height - stopping_m)));
      }
      dynamics_.setCommand(limited);
      control_ = ControlState::kFlying;
    }
    dynamics_.step(dt);
    const double h = dynamics_.state().position_W.z() - ground_z_m_;
    if (control_ == ControlState::kLanding && h <= kLandedTolerance_m) {
      control_ = ControlState::kLanded;
      DynamicsState landed = dynamics_.state();
      landed.position_W.z() = ground_z_m_;
      landed.velocity_W.setZero();
      landed.roll_rad = landed.pitch_rad = landed.yaw_rate_radps = 0.0;
      dynamics_.reset(landed);
      dynamics_.setHover();
    }
  }
  const double drain_per_s = 100.0 / (config_.battery_flight_minutes * 60.0);
  battery_percent_ = std::max(0.0, battery_percent_ - drain_per_s * dt * (airborne() ? 1.0 : kIdleDrainFraction));
  if (battery_percent_ <= 0.0 && (control_ == ControlState::kHovering || control_ == ControlState::kFlying)) {
    control_ = ControlState::kLanding;  // empty battery: the firmware lands
  }
}

void EmulatedDrone::sendNavdata(Clock::time_point now) {
  const std::uint32_t state = stateWord();
  ++navdata_sequence_;
  if (bootstrap_) {
    tx_buffer_ = encodeBootstrapNavdata(state, navdata_sequence_);
  } else {
    Navdata& n = packet_;
    n = Navdata();
    n.state = state;
    n.sequence = navdata_sequence_;
    n.vision_defined = 0;
    // What the drone reports: its state with the configured sensor noise (zero by default).
    DynamicsState s = dynamics_.state();
    s.velocity_W += Eigen::Vector3d(link_.velocityNoise(), link_.velocityNoise(), link_.velocityNoise());
    s.roll_rad += link_.attitudeNoise();
    s.pitch_rad += link_.attitudeNoise();
    s.yaw_rad += link_.attitudeNoise();
    const Eigen::Vector3d v_B = worldToBody(s.velocity_W, s.yaw_rad);
    const double height_m = s.position_W.z() - ground_z_m_ + link_.altitudeNoise();
    auto want = [&](int tag) { return (options_mask_ & (1u << tag)) != 0; };
    if (want(kTagDemo)) {
      NavdataDemo d;
      d.ctrl_state = makeCtrlState(control_, watchdog_hold_ ? 8 : 0);
      d.vbat_flying_percentage = static_cast<std::uint32_t>(std::lround(battery_percent_));
      d.theta = static_cast<float>(-s.pitch_rad * kRadToMdeg);  // raw: nose up positive
      d.phi = static_cast<float>(s.roll_rad * kRadToMdeg);      // raw: right side down positive
      d.psi = static_cast<float>(-s.yaw_rad * kRadToMdeg);      // raw: clockwise positive
      d.altitude = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      d.vx = static_cast<float>(v_B.x() * 1000.0);   // forward
      d.vy = static_cast<float>(-v_B.y() * 1000.0);  // right
      d.vz = static_cast<float>(-v_B.z() * 1000.0);  // down
      d.detection_camera_type = 3;
      n.demo = d;
    }
    if (want(kTagTime)) n.time = NavdataTime{NavdataTime::fromSeconds(secondsBetween(start_time_, now))};
    if (want(kTagRawMeasures)) {
      NavdataRawMeasures r;
      r.vbat_raw = static_cast<std::uint32_t>(10500 + 20 * battery_percent_);  // 3S LiPo, 10.5..12.5 V
      r.alt_temp_raw = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      n.raw_measures = r;
    }
    if (want(kTagPhysMeasures)) {
      const Eigen::Vector3d a_B = worldToBody(dynamics_.acceleration_W(), s.yaw_rad);
      NavdataPhysMeasures p;
      p.accs_temp = 45.0f;
      p.phys_accs = {static_cast<float>(a_B.x() / kGravity * 1000.0), static_cast<float>(-a_B.y() / kGravity * 1000.0),
                     static_cast<float>(-(a_B.z() + kGravity) / kGravity * 1000.0)};
      p.phys_gyros = {0.f, 0.f, static_cast<float>(-s.yaw_rate_radps * 180.0 / M_PI)};
      n.phys_measures = p;
    }
    if (want(kTagPwm)) {
      NavdataPwm p;
      const std::uint8_t pwm = airborne() && !emergency_ ? kHoverPwm : 0;
      p.motor = {pwm, pwm, pwm, pwm};
      n.pwm = p;
    }
    if (want(kTagAltitude)) {
      NavdataAltitude a;
      a.altitude_vision = a.altitude_raw = a.altitude_ref = static_cast<std::int32_t>(std::lround(height_m * 1000.0));
      a.altitude_vz = static_cast<float>(s.velocity_W.z() * 1000.0);
      n.altitude = a;
    }
    if (want(kTagVisionDetect)) n.vision_detect = NavdataVisionDetect{};
    if (want(kTagWatchdog)) n.watchdog = NavdataWatchdog{};
    if (want(kTagPressureRaw)) {
      NavdataPressureRaw p;
      p.pressure = static_cast<std::int32_t>(std::lround(101325.0 - 12.0 * s.position_W.z()));
      p.temperature = 250;
      n.pressure_raw = p;
    }
    if (want(kTagMagneto)) {
      NavdataMagneto m;
      m.heading_fusion_unwrapped = m.heading_unwrapped = static_cast<float>(-s.yaw_rad * 180.0 / M_PI);
      m.magneto_calibration_ok = 1;
      // A level drone in a field pointing north (+y world) and down, in raw axes (x fwd, y right,
      // z down), so that ardrone/mag turns with the heading.
      const Eigen::Vector3d field_W(0.0, 200.0, -400.0);
      const Eigen::Vector3d field_B = worldToBody(field_W, s.yaw_rad);
      m.mx = static_cast<std::int16_t>(std::lround(field_B.x()));
      m.my = static_cast<std::int16_t>(std::lround(-field_B.y()));
      m.mz = static_cast<std::int16_t>(std::lround(-field_B.z()));
      n.magneto = m;
    }
    if (want(kTagWindSpeed)) n.wind_speed = NavdataWindSpeed{};
    if (want(kTagWifi)) n.wifi = NavdataWifi{};
    for (std::uint16_t tag = 0; tag < kNavdataOptionCount; ++tag) {
      const bool modelled = tag == kTagDemo || tag == kTagTime || tag == kTagRawMeasures ||
                            tag == kTagPhysMeasures || tag == kTagPwm || tag == kTagAltitude ||
                            tag == kTagVisionDetect || tag == kTagWatchdog || tag == kTagPressureRaw ||
                            tag == kTagMagneto || tag == kTagWindSpeed || tag == kTagWifi;
      // The firmware profile's option sizes: a grown option is our struct followed by zeros.
      const std::uint16_t size = profile_.option_sizes[tag];
      if (!modelled && want(tag)) n.other_options.push_back(zeroOption(tag, size));
      if (modelled && size != kNavdataOptionSizes[tag]) n.option_size[tag] = size;
    }
    encodeNavdata(n, tx_buffer_);
  }
  if (link_.dropNavdata()) return;  // lost on the way (Wi-Fi)
  try {
    if (navdata_socket_.sendTo(subscriber_, tx_buffer_.data(), tx_buffer_.size())) ++navdata_sent_;
  } catch (const std::exception&) {
  }
}

}  // namespace ardrone
}  // namespace pf_tracker
