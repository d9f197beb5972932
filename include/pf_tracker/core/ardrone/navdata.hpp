// AR.Drone 2.0 navdata codec (ARDRONE_PROTOCOL.md section 5), pure C++17, no ROS.
//
// Little-endian packet: 16-byte header, then options `u16 tag, u16 size (incl. 4-byte header),
// data`, the checksum option (tag 0xFFFF, size 8) last. The parser walks the options with bounds
// checks and, as the drone's own SDK does (navdata_unpack_option), decodes the first
// min(option size, struct size) bytes of each option and moves on by the option's own size: real
// firmwares send pwm 76 or 92, magneto 75 or 83, wind 56 or 64, zimmu_3000 12 or 216 bytes. Only the
// header, the checksum and the demo size (148, "must be constant" in navdata_common.h) reject a
// packet, besides bytes that cannot be walked (truncation, size < 4). Options it does not model are
// kept raw and the sizes/tails of the modelled ones are remembered, so parse -> encode reproduces a
// packet byte for byte. It never throws on input bytes; it returns the reason.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace pf_tracker {
namespace ardrone {

constexpr std::uint32_t kNavdataHeader = 0x55667788u;
constexpr std::size_t kNavdataHeaderSize = 16;
constexpr std::size_t kNavdataOptionHeaderSize = 4;
constexpr std::size_t kNavdataChecksumSize = 8;
constexpr std::size_t kNavdataMaxSize = 4096;
constexpr std::uint32_t kNavdataFirstSequence = 1;

// ---- drone state word: bit numbers and masks ----
enum StateBit : unsigned {
  kStateFlying = 0,
  kStateVideoEnabled = 1,
  kStateVisionEnabled = 2,
  kStateControlAlgo = 3,       ///< 0 euler, 1 angular rate
  kStateAltitudeControl = 4,
  kStateUserStart = 5,         ///< START (takeoff) button feedback
  kStateCommandAck = 6,
  kStateCameraReady = 7,
  kStateTravelling = 8,
  kStateUsbReady = 9,
  kStateNavdataDemo = 10,
  kStateNavdataBootstrap = 11,
  kStateMotorsProblem = 12,
  kStateComLost = 13,
  kStateSoftwareFault = 14,
  kStateVbatLow = 15,
  kStateUserEmergencyLanding = 16,
  kStateTimerElapsed = 17,
  kStateMagnetoNeedsCalib = 18,
  kStateAnglesOutOfRange = 19,
  kStateTooMuchWind = 20,
  kStateUltrasoundDeaf = 21,
  kStateCutoutDetected = 22,
  kStatePicVersionOk = 23,
  kStateAtCodecThreadOn = 24,
  kStateNavdataThreadOn = 25,
  kStateVideoThreadOn = 26,
  kStateAcquisitionThreadOn = 27,
  kStateCtrlWatchdog = 28,
  kStateAdcWatchdog = 29,
  kStateComWatchdog = 30,
  kStateEmergency = 31,
};
constexpr std::uint32_t stateMask(StateBit b) { return 1u << static_cast<unsigned>(b); }
constexpr bool stateHas(std::uint32_t state, StateBit b) { return (state & stateMask(b)) != 0; }
/// snake_case name of state bit 0..31 ("flying", ..., "emergency"); "invalid" otherwise.
const char* stateBitName(unsigned bit);

// ---- control state (demo.ctrl_state: major in the high 16 bits, minor in the low 16) ----
enum class ControlState : std::uint16_t {
  kDefault = 0, kInit = 1, kLanded = 2, kFlying = 3, kHovering = 4, kTest = 5,
  kTakingOff = 6, kGotoFix = 7, kLanding = 8, kLooping = 9
};
constexpr std::uint32_t makeCtrlState(ControlState major, std::uint16_t minor = 0) {
  return (static_cast<std::uint32_t>(major) << 16) | minor;
}
constexpr std::uint16_t ctrlMajor(std::uint32_t ctrl_state) {
  return static_cast<std::uint16_t>(ctrl_state >> 16);
}
const char* controlStateName(std::uint16_t major);

// ---- option tags and their sizes (bytes, including the 4-byte option header) ----
enum NavdataTag : std::uint16_t {
  kTagDemo = 0, kTagTime = 1, kTagRawMeasures = 2, kTagPhysMeasures = 3, kTagGyrosOffsets = 4,
  kTagEulerAngles = 5, kTagReferences = 6, kTagTrims = 7, kTagRcReferences = 8, kTagPwm = 9,
  kTagAltitude = 10, kTagVisionRaw = 11, kTagVisionOf = 12, kTagVision = 13, kTagVisionPerf = 14,
  kTagTrackersSend = 15, kTagVisionDetect = 16, kTagWatchdog = 17, kTagAdcDataFrame = 18,
  kTagVideoStream = 19, kTagGames = 20, kTagPressureRaw = 21, kTagMagneto = 22,
  kTagWindSpeed = 23, kTagKalmanPressure = 24, kTagHdvideoStream = 25, kTagWifi = 26,
  kTagZimmu3000 = 27, kTagChecksum = 0xFFFF
};
constexpr std::size_t kNavdataOptionCount = 28;  ///< tags 0..27
/// The sizes of the 2.4.x firmware of the real capture (node-ar-drone's fixture). For the options we
/// model this is also the size of our struct layout; other firmwares send other sizes (see above).
constexpr std::array<std::uint16_t, kNavdataOptionCount> kNavdataOptionSizes = {
    148, 8, 52, 46, 16, 12, 88, 16, 24, 76, 56, 16, 44, 92,
    108, 364, 328, 8, 40, 65, 12, 18, 75, 56, 72, 32, 8, 216};
/// navdata_options mask of the firmware's demo default: demo + vision_detect.
constexpr std::uint32_t kDemoOptionsMask = (1u << kTagDemo) | (1u << kTagVisionDetect);
/// Every option 0..27 (what ardrone_autonomy requests in full mode).
constexpr std::uint32_t kAllOptionsMask = (1u << kNavdataOptionCount) - 1u;

// ---- the options we model (field names as in the SDK's navdata_common.h; units in comments) ----
struct NavdataDemo {                       // tag 0
  std::uint32_t ctrl_state = 0;            ///< major << 16 | minor
  std::uint32_t vbat_flying_percentage = 0;  ///< [%]
  float theta = 0.f;                       ///< pitch [mdeg], > 0 nose up
  float phi = 0.f;                         ///< roll [mdeg], > 0 right side down
  float psi = 0.f;                         ///< yaw [mdeg], grows clockwise
  std::int32_t altitude = 0;               ///< [mm]
  float vx = 0.f, vy = 0.f, vz = 0.f;      ///< body frame [mm/s]: forward, right, down
  std::uint32_t num_frames = 0;
  std::array<float, 9> detection_camera_rot{};
  std::array<float, 3> detection_camera_trans{};
  std::uint32_t detection_tag_index = 0;
  std::uint32_t detection_camera_type = 0;
  std::array<float, 9> drone_camera_rot{};
  std::array<float, 3> drone_camera_trans{};
};

struct NavdataTime {  // tag 1
  std::uint32_t time = 0;  ///< top 11 bits seconds, low 21 bits microseconds
  double seconds() const { return (time >> 21) + (time & 0x1FFFFFu) * 1e-6; }
  static std::uint32_t fromSeconds(double s);
};

struct NavdataRawMeasures {  // tag 2
  std::array<std::uint16_t, 3> raw_accs{};
  std::array<std::int16_t, 3> raw_gyros{};
  std::array<std::int16_t, 2> raw_gyros_110{};
  std::uint32_t vbat_raw = 0;  ///< battery [mV]
  std::uint16_t us_debut_echo = 0, us_fin_echo = 0, us_association_echo = 0, us_distance_echo = 0;
  std::uint16_t us_courbe_temps = 0, us_courbe_valeur = 0, us_courbe_ref = 0;
  std::uint16_t flag_echo_ini = 0, nb_echo = 0;
  std::uint32_t sum_echo = 0;
  std::int32_t alt_temp_raw = 0;
  std::int16_t gradient = 0;
};

struct NavdataPhysMeasures {  // tag 3
  float accs_temp = 0.f;  ///< [K]
  std::uint16_t gyro_temp = 0;
  std::array<float, 3> phys_accs{};   ///< [mg] raw frame (x fwd, y right, z down)
  std::array<float, 3> phys_gyros{};  ///< [deg/s] raw frame
  std::uint32_t alim3V3 = 0, vrefEpson = 0, vrefIDG = 0;
};

struct NavdataPwm {  // tag 9
  std::array<std::uint8_t, 4> motor{};      ///< motor1..4 PWM [0..255]
  std::array<std::uint8_t, 4> sat_motor{};
  float gaz_feed_forward = 0.f, gaz_altitude = 0.f, altitude_integral = 0.f, vz_ref = 0.f;
  std::int32_t u_pitch = 0, u_roll = 0, u_yaw = 0;
  float yaw_u_I = 0.f;
  std::int32_t u_pitch_planif = 0, u_roll_planif = 0, u_yaw_planif = 0;
  float u_gaz_planif = 0.f;
  std::array<std::uint16_t, 4> current_motor{};
  float altitude_prop = 0.f, altitude_der = 0.f;
};

struct NavdataAltitude {  // tag 10
  std::int32_t altitude_vision = 0;  ///< [mm]
  float altitude_vz = 0.f;           ///< [mm/s]
  std::int32_t altitude_ref = 0;     ///< [mm]
  std::int32_t altitude_raw = 0;     ///< [mm]
  float obs_accZ = 0.f, obs_alt = 0.f;
  std::array<float, 3> obs_x{};
  std::uint32_t obs_state = 0;
  std::array<float, 2> est_vb{};
  std::uint32_t est_state = 0;
};

struct NavdataVisionDetect {  // tag 16
  std::uint32_t nb_detected = 0;
  std::array<std::uint32_t, 4> type{}, xc{}, yc{}, width{}, height{}, dist{};
  std::array<float, 4> orientation_angle{};
  std::array<float, 36> rotation{};     ///< 4 x 3x3
  std::array<float, 12> translation{};  ///< 4 x 3
  std::array<std::uint32_t, 4> camera_source{};
};

struct NavdataWatchdog {  // tag 17
  std::int32_t watchdog = 0;
};

struct NavdataPressureRaw {  // tag 21
  std::int32_t up = 0;
  std::int16_t ut = 0;
  std::int32_t temperature = 0;  ///< [0.1 degC]
  std::int32_t pressure = 0;     ///< [Pa]
};

struct NavdataMagneto {  // tag 22
  std::int16_t mx = 0, my = 0, mz = 0;
  std::array<float, 3> magneto_raw{}, magneto_rectified{}, magneto_offset{};
  float heading_unwrapped = 0.f, heading_gyro_unwrapped = 0.f, heading_fusion_unwrapped = 0.f;
  std::uint8_t magneto_calibration_ok = 0;
  std::uint32_t magneto_state = 0;
  float magneto_radius = 0.f, error_mean = 0.f, error_var = 0.f;
};

struct NavdataWindSpeed {  // tag 23
  float wind_speed = 0.f;  ///< [m/s]
  float wind_angle = 0.f;  ///< [deg]
  float wind_compensation_theta = 0.f, wind_compensation_phi = 0.f;
  std::array<float, 6> state{};
  std::array<float, 3> magneto_debug{};
};

struct NavdataWifi {  // tag 26
  std::uint32_t link_quality = 0;
};

/// An option we do not model: its tag and the bytes after its 4-byte header.
struct RawOption {
  std::uint16_t tag = 0;
  std::vector<std::uint8_t> data;
};

struct Navdata {
  std::uint32_t header = kNavdataHeader;
  std::uint32_t state = 0;
  std::uint32_t sequence = 0;
  std::uint32_t vision_defined = 0;
  std::optional<NavdataDemo> demo;
  std::optional<NavdataTime> time;
  std::optional<NavdataRawMeasures> raw_measures;
  std::optional<NavdataPhysMeasures> phys_measures;
  std::optional<NavdataPwm> pwm;
  std::optional<NavdataAltitude> altitude;
  std::optional<NavdataVisionDetect> vision_detect;
  std::optional<NavdataWatchdog> watchdog;
  std::optional<NavdataPressureRaw> pressure_raw;
  std::optional<NavdataMagneto> magneto;
  std::optional<NavdataWindSpeed> wind_speed;
  std::optional<NavdataWifi> wifi;
  std::vector<RawOption> other_options;  ///< ascending tag order
  /// Wire size of each modelled option when it differs from kNavdataOptionSizes (0: that size).
  /// The parser records it; the encoder sends it (an emulated firmware profile sets it).
  std::array<std::uint16_t, kNavdataOptionCount> option_size{};
  /// Bytes a firmware appended after a modelled option's struct (option larger than our layout),
  /// ascending tag order; the encoder sends zeros where a larger option_size has no tail here.
  std::vector<RawOption> option_tails;
  std::uint32_t checksum = 0;            ///< as received (parse); the encoder computes its own
  std::size_t checksum_offset = 0;       ///< packet offset of the checksum option (parse)

  bool has(StateBit b) const { return stateHas(state, b); }
  bool bootstrap() const { return has(kStateNavdataBootstrap); }
  void clear();
};

enum class NavdataError : std::uint8_t {
  kOk,
  kTooShort,          ///< fewer than 16 header bytes
  kTooLong,           ///< more than 4096 bytes
  kBadHeader,         ///< first word is not 0x55667788
  kTruncated,         ///< an option runs beyond the buffer, or the checksum option is missing
  kBadOptionSize,     ///< size < 4, checksum size != 8, or demo size != 148
  kDuplicateOption,
  kTrailingBytes,     ///< bytes after the checksum option
  kBadChecksum,
};
const char* navdataErrorName(NavdataError e);

struct NavdataParseResult {
  NavdataError error = NavdataError::kOk;
  std::size_t offset = 0;    ///< byte offset where the problem was found
  std::uint16_t tag = 0;     ///< option tag involved (kBadOptionSize / kTruncated / duplicate)
  std::uint32_t expected = 0, actual = 0;  ///< checksum or size involved
  bool ok() const { return error == NavdataError::kOk; }
  /// Human-readable reason, e.g. "bad checksum: computed 46180, packet says 46179".
  std::string message() const;
};

/// Byte sum of data[0, size) (the navdata checksum of what precedes the checksum option).
std::uint32_t navdataChecksum(const std::uint8_t* data, std::size_t size);

/// Parses one datagram into `out` (cleared first). Never throws on bad bytes.
NavdataParseResult parseNavdata(const std::uint8_t* data, std::size_t size, Navdata& out);
NavdataParseResult parseNavdata(const std::vector<std::uint8_t>& packet, Navdata& out);

/// Serialises `n` (header, present options in ascending tag order, computed checksum) into `out`.
void encodeNavdata(const Navdata& n, std::vector<std::uint8_t>& out);
std::vector<std::uint8_t> encodeNavdata(const Navdata& n);
/// The 24-byte bootstrap packet: header with `state`, `sequence`, vision flag 0, then the checksum.
std::vector<std::uint8_t> encodeBootstrapNavdata(std::uint32_t state, std::uint32_t sequence);
/// A zero-filled option of the capture firmware's size (or `size` bytes including the 4-byte header
/// when > 0), for tags we do not model (emulator output).
RawOption zeroOption(std::uint16_t tag, std::uint16_t size = 0);

/// The values ardrone_autonomy publishes, in its units and REP-103 sign conventions
/// (ARDRONE_PROTOCOL.md section 6). Fields missing from the packet stay zero.
struct AutonomyNavdata {
  float batteryPercent = 0.f;  ///< [%]
  std::uint32_t state = 0;     ///< ctrl_state >> 16
  std::int32_t magX = 0, magY = 0, magZ = 0;
  std::int32_t pressure = 0;   ///< [Pa]
  std::int32_t temp = 0;       ///< pressure sensor temperature [0.1 degC]
  float wind_speed = 0.f, wind_angle = 0.f, wind_comp_angle = 0.f;
  float rotX = 0.f, rotY = 0.f, rotZ = 0.f;  ///< roll left-down positive, pitch nose-down positive, yaw CCW [deg]
  std::int32_t altd = 0;                     ///< [mm]
  float vx = 0.f, vy = 0.f, vz = 0.f;        ///< [mm/s] x fwd, y left, z up
  float ax = 0.f, ay = 0.f, az = 0.f;        ///< [g]
  std::array<float, 3> gyro_dps{};           ///< [deg/s] x fwd, y left, z up
  bool has_imu = false;                      ///< phys_measures present
  std::array<std::uint8_t, 4> motor{};
  std::uint32_t tags_count = 0;
  float tm = 0.f;  ///< [us]
};
/// Throws std::invalid_argument naming the field if a value used is NaN/Inf or the demo option is
/// missing (a packet that cannot drive a controller).
AutonomyNavdata toAutonomyNavdata(const Navdata& n);

}  // namespace ardrone
}  // namespace pf_tracker
