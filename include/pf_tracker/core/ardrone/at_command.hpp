// AR.Drone 2.0 AT command codec (ARDRONE_PROTOCOL.md sections 2-3), pure C++17, no ROS.
//
// Encoder: builds `AT*<NAME>=<seq>,...\r` strings with their own sequence counter and packs them
// into datagrams of at most 1024 characters without splitting a command.
// Decoder (the emulator side): splits a datagram on CR, LF or CRLF, applies the sequence rule
// (accept seq == 1 or seq > last), checks the argument count and types of every known command and
// counts each rejected line by reason. It never throws on input bytes.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace pf_tracker {
namespace ardrone {

// ---- protocol constants (one place for all of them) ----
constexpr std::uint16_t kNavdataPort = 5554;       ///< UDP, drone -> client
constexpr std::uint16_t kVideoPort = 5555;         ///< TCP, PaVE-framed H.264, drone -> client
constexpr std::uint16_t kAtPort = 5556;            ///< UDP, client -> drone
constexpr std::uint16_t kControlPort = 5559;       ///< TCP, configuration dump
constexpr std::size_t kMaxAtDatagramChars = 1024;  ///< a longer datagram is dropped entirely
constexpr char kAtTerminator = '\r';               ///< what every real client sends

constexpr std::uint32_t kRefBase = 0x11540000u;        ///< neutral trim fields (290717696)
constexpr std::uint32_t kRefEmergencyBit = 1u << 8;    ///< SELECT
constexpr std::uint32_t kRefTakeoffBit = 1u << 9;      ///< START (a level, not an edge)

constexpr int kPcmdFlagProgressive = 1 << 0;  ///< use the arguments; 0 means "hover"
constexpr int kPcmdFlagCombinedYaw = 1 << 1;
constexpr int kPcmdFlagAbsolute = 1 << 2;     ///< PCMD_MAG absolute control

constexpr int kCtrlNoControl = 0;
constexpr int kCtrlCfgGet = 4;   ///< send the configuration dump over TCP 5559
constexpr int kCtrlAck = 5;      ///< clear the ACK state bit (6)
constexpr int kCtrlCustomCfgGet = 6;

constexpr int kMaxFlightAnimation = 19;  ///< ids 0..19 (PHI_M30 .. FLIP_RIGHT)
constexpr int kMaxLedAnimation = 20;     ///< ids 0..20 (BLINK_GREEN_RED .. BLINK_STANDARD)

/// The int32 whose bit pattern equals the IEEE-754 float32 `value` (how AT floats are sent).
std::int32_t floatToAtInt(float value);
/// Inverse of floatToAtInt.
float atIntToFloat(std::int32_t bits);

/// AT*REF argument: the SDK base value plus the START / SELECT bits.
std::uint32_t refValue(bool takeoff, bool emergency);

/// Builds AT commands with a private sequence counter (the first command gets `first_sequence`,
/// then +1 per command). Float arguments must be finite; PCMD fractions must lie in [-1, 1]
/// (std::invalid_argument naming the argument otherwise). Each call returns one terminated command.
class AtEncoder {
 public:
  explicit AtEncoder(std::uint32_t first_sequence = 1) : next_(first_sequence) {}

  std::string ref(bool takeoff, bool emergency);
  std::string refRaw(std::uint32_t input);
  /// roll, pitch, gaz, yaw: fractions of euler_angle_max / control_vz_max / control_yaw.
  std::string pcmd(int flag, float roll, float pitch, float gaz, float yaw);
  std::string pcmdMag(int flag, float roll, float pitch, float gaz, float yaw, float psi,
                      float psi_accuracy);
  std::string ftrim();
  std::string calib(int device);
  /// Key and value must not contain a double quote, CR or LF.
  std::string config(const std::string& key, const std::string& value);
  std::string configIds(const std::string& session, const std::string& user,
                        const std::string& application);
  std::string comwdg();
  std::string ctrl(int mode, int argument = 0);
  /// freq_hz finite and > 0, duration_s >= 0.
  std::string led(int animation, float freq_hz, int duration_s);
  std::string anim(int animation, int duration_ms);

  std::uint32_t nextSequence() const { return next_; }
  /// Restart at 1 (what the SDK does after a com watchdog / reconnection).
  void resetSequence() { next_ = 1; }

 private:
  std::string begin(const char* name);
  std::uint32_t next_;
};

/// Joins commands into datagrams of at most kMaxAtDatagramChars characters, never splitting one.
/// Throws std::invalid_argument if a single command is longer than the limit.
std::vector<std::string> packAtCommands(const std::vector<std::string>& commands);

// ---- decoder ----
enum class AtType : std::uint8_t {
  kRef, kPcmd, kPcmdMag, kFtrim, kCalib, kConfig, kConfigIds, kComwdg, kCtrl, kLed, kAnim, kOther
};

/// One accepted command. Integer and float arguments are in `ints` (floats as their bit pattern,
/// convert with atIntToFloat), quoted arguments in `strings` (quotes removed), in order.
struct AtCommand {
  AtType type = AtType::kOther;
  std::string name;  ///< e.g. "PCMD"
  std::uint32_t sequence = 0;
  std::vector<std::int32_t> ints;
  std::vector<std::string> strings;
};

enum class AtReject : std::uint8_t {
  kDatagramTooLong,   ///< more than 1024 characters: the whole datagram is dropped
  kNotAtCommand,      ///< does not start with "AT*" or has no '='
  kBadSequence,       ///< missing or non-numeric sequence number
  kStaleSequence,     ///< seq != 1 and seq <= last accepted
  kBadArgument,       ///< an argument is not an int32 / quoted string as the command requires
  kWrongArgumentCount,
  kCount
};
const char* atRejectName(AtReject reason);

struct AtDecoderStats {
  std::uint64_t accepted = 0;
  std::uint64_t unknown_ignored = 0;  ///< well-formed commands of a type we do not model
  std::array<std::uint64_t, static_cast<std::size_t>(AtReject::kCount)> rejected{};
  std::uint64_t totalRejected() const;
};

class AtDecoder {
 public:
  /// Decodes one datagram; appends accepted commands to `out` in order. Never throws on bad bytes.
  void decode(std::string_view datagram, std::vector<AtCommand>& out);
  std::vector<AtCommand> decode(std::string_view datagram);

  const AtDecoderStats& stats() const { return stats_; }
  /// Forget the last sequence number (the next command is accepted whatever its number).
  void resetSequence() { have_last_ = false; }
  std::uint32_t lastSequence() const { return last_; }

 private:
  void decodeLine(std::string_view line, std::vector<AtCommand>& out);
  void reject(AtReject r) { ++stats_.rejected[static_cast<std::size_t>(r)]; }
  AtDecoderStats stats_;
  std::uint32_t last_ = 0;
  bool have_last_ = false;
};

}  // namespace ardrone
}  // namespace pf_tracker
