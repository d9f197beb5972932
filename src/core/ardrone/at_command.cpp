#include "pf_tracker/core/ardrone/at_command.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "pf_tracker/core/util/validation.hpp"

namespace pf_tracker {
namespace ardrone {

std::int32_t floatToAtInt(float value) {
  static_assert(sizeof(float) == sizeof(std::int32_t), "float32 expected");
  std::int32_t bits;
  std::memcpy(&bits, &value, sizeof bits);
  return bits;
}

float atIntToFloat(std::int32_t bits) {
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

std::uint32_t refValue(bool takeoff, bool emergency) {
  return kRefBase | (takeoff ? kRefTakeoffBit : 0u) | (emergency ? kRefEmergencyBit : 0u);
}

namespace {

void appendInt(std::string& s, long long v) {
  char buf[24];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  s.append(buf, res.ptr);
}

void appendArg(std::string& s, long long v) {
  s.push_back(',');
  appendInt(s, v);
}

void appendFloatArg(std::string& s, const char* field, float v) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("AT command argument ") + field +
                                " must be finite, got " + std::to_string(v));
  }
  appendArg(s, floatToAtInt(v));
}

void requireQuotable(const char* field, const std::string& v) {
  if (v.find_first_of("\"\r\n") != std::string::npos) {
    throw std::invalid_argument(std::string("AT command argument ") + field +
                                " must not contain a quote, CR or LF: '" + v + "'");
  }
}

void appendQuoted(std::string& s, const std::string& v) {
  s += ",\"";
  s += v;
  s.push_back('"');
}

void requireFraction(const char* field, float v) {
  requireInRange(std::string("PCMD ") + field, v, -1.0, 1.0);
}

}  // namespace

std::string AtEncoder::begin(const char* name) {
  std::string s;
  s.reserve(64);
  s += "AT*";
  s += name;
  s.push_back('=');
  appendInt(s, next_++);
  return s;
}

std::string AtEncoder::ref(bool takeoff, bool emergency) {
  return refRaw(refValue(takeoff, emergency));
}

std::string AtEncoder::refRaw(std::uint32_t input) {
  std::string s = begin("REF");
  appendArg(s, static_cast<std::int32_t>(input));
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::pcmd(int flag, float roll, float pitch, float gaz, float yaw) {
  requireFraction("roll", roll);
  requireFraction("pitch", pitch);
  requireFraction("gaz", gaz);
  requireFraction("yaw", yaw);
  std::string s = begin("PCMD");
  appendArg(s, flag);
  appendFloatArg(s, "roll", roll);
  appendFloatArg(s, "pitch", pitch);
  appendFloatArg(s, "gaz", gaz);
  appendFloatArg(s, "yaw", yaw);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::pcmdMag(int flag, float roll, float pitch, float gaz, float yaw, float psi,
                               float psi_accuracy) {
  requireFraction("roll", roll);
  requireFraction("pitch", pitch);
  requireFraction("gaz", gaz);
  requireFraction("yaw", yaw);
  requireFraction("psi", psi);
  requireFraction("psi_accuracy", psi_accuracy);
  std::string s = begin("PCMD_MAG");
  appendArg(s, flag);
  appendFloatArg(s, "roll", roll);
  appendFloatArg(s, "pitch", pitch);
  appendFloatArg(s, "gaz", gaz);
  appendFloatArg(s, "yaw", yaw);
  appendFloatArg(s, "psi", psi);
  appendFloatArg(s, "psi_accuracy", psi_accuracy);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::ftrim() {
  std::string s = begin("FTRIM");
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::calib(int device) {
  std::string s = begin("CALIB");
  appendArg(s, device);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::config(const std::string& key, const std::string& value) {
  requireQuotable("key", key);
  requireQuotable("value", value);
  std::string s = begin("CONFIG");
  appendQuoted(s, key);
  appendQuoted(s, value);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::configIds(const std::string& session, const std::string& user,
                                 const std::string& application) {
  requireQuotable("session", session);
  requireQuotable("user", user);
  requireQuotable("application", application);
  std::string s = begin("CONFIG_IDS");
  appendQuoted(s, session);
  appendQuoted(s, user);
  appendQuoted(s, application);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::comwdg() {
  std::string s = begin("COMWDG");
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::ctrl(int mode, int argument) {
  std::string s = begin("CTRL");
  appendArg(s, mode);
  appendArg(s, argument);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::led(int animation, float freq_hz, int duration_s) {
  requireInRange("LED animation", animation, 0, kMaxLedAnimation);
  requirePositive("LED freq_hz", freq_hz);
  requireNonNegative("LED duration_s", duration_s);
  std::string s = begin("LED");
  appendArg(s, animation);
  appendFloatArg(s, "freq_hz", freq_hz);
  appendArg(s, duration_s);
  s.push_back(kAtTerminator);
  return s;
}

std::string AtEncoder::anim(int animation, int duration_ms) {
  requireInRange("ANIM animation", animation, 0, kMaxFlightAnimation);
  requireNonNegative("ANIM duration_ms", duration_ms);
  std::string s = begin("ANIM");
  appendArg(s, animation);
  appendArg(s, duration_ms);
  s.push_back(kAtTerminator);
  return s;
}

std::vector<std::string> packAtCommands(const std::vector<std::string>& commands) {
  std::vector<std::string> out;
  std::string current;
  for (const auto& c : commands) {
    if (c.size() > kMaxAtDatagramChars) {
      throw std::invalid_argument("AT command longer than " + std::to_string(kMaxAtDatagramChars) +
                                  " characters (" + std::to_string(c.size()) + ")");
    }
    if (current.size() + c.size() > kMaxAtDatagramChars) {
      out.push_back(std::move(current));
      current.clear();
    }
    current += c;
  }
  if (!current.empty()) out.push_back(std::move(current));
  return out;
}

// ---------------------------------------------------------------- decoder

const char* atRejectName(AtReject reason) {
  switch (reason) {
    case AtReject::kDatagramTooLong: return "datagram longer than 1024 characters";
    case AtReject::kNotAtCommand: return "not an AT* command";
    case AtReject::kBadSequence: return "missing or non-numeric sequence number";
    case AtReject::kStaleSequence: return "sequence number not newer than the last";
    case AtReject::kBadArgument: return "malformed argument";
    case AtReject::kWrongArgumentCount: return "wrong number of arguments";
    case AtReject::kCount: break;
  }
  return "unknown";
}

std::uint64_t AtDecoderStats::totalRejected() const {
  std::uint64_t n = 0;
  for (auto r : rejected) n += r;
  return n;
}

namespace {

struct ArgSpec {
  const char* name;
  AtType type;
  int min_ints, max_ints;  // number of integer arguments accepted
  int strings;             // number of quoted arguments (all ints or all strings, never mixed)
  bool known_arity;
};

constexpr ArgSpec kSpecs[] = {
    {"REF", AtType::kRef, 1, 1, 0, true},
    {"PCMD", AtType::kPcmd, 5, 5, 0, true},
    {"PCMD_MAG", AtType::kPcmdMag, 7, 7, 0, true},
    {"FTRIM", AtType::kFtrim, 0, 0, 0, true},
    {"CALIB", AtType::kCalib, 1, 1, 0, true},
    {"CONFIG", AtType::kConfig, 0, 0, 2, true},
    {"CONFIG_IDS", AtType::kConfigIds, 0, 0, 3, true},
    {"COMWDG", AtType::kComwdg, 0, 0, 0, true},
    {"CTRL", AtType::kCtrl, 1, 2, 0, true},
    {"LED", AtType::kLed, 3, 3, 0, true},
    {"ANIM", AtType::kAnim, 2, 2, 0, true},
};

bool parseInt32(std::string_view s, std::int32_t& out) {
  if (s.empty()) return false;
  long long v = 0;
  const char* first = s.data();
  const char* last = s.data() + s.size();
  if (*first == '+') ++first;
  const auto res = std::from_chars(first, last, v);
  if (res.ec != std::errc() || res.ptr != last) return false;
  // Accept the unsigned spelling of a 32-bit pattern too (some clients print REF as unsigned).
  if (v < std::numeric_limits<std::int32_t>::min() ||
      v > static_cast<long long>(std::numeric_limits<std::uint32_t>::max())) {
    return false;
  }
  out = static_cast<std::int32_t>(static_cast<std::uint32_t>(static_cast<std::int64_t>(v)));
  return true;
}

bool parseSequence(std::string_view s, std::uint32_t& out) {
  if (s.empty()) return false;
  unsigned long long v = 0;
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  if (res.ec != std::errc() || res.ptr != s.data() + s.size()) return false;
  if (v > std::numeric_limits<std::uint32_t>::max()) return false;
  out = static_cast<std::uint32_t>(v);
  return true;
}

}  // namespace

std::vector<AtCommand> AtDecoder::decode(std::string_view datagram) {
  std::vector<AtCommand> out;
  decode(datagram, out);
  return out;
}

void AtDecoder::decode(std::string_view datagram, std::vector<AtCommand>& out) {
  if (datagram.size() > kMaxAtDatagramChars) {
    reject(AtReject::kDatagramTooLong);
    return;
  }
  std::size_t start = 0;
  while (start < datagram.size()) {
    std::size_t end = datagram.find_first_of("\r\n", start);
    if (end == std::string_view::npos) end = datagram.size();
    if (end > start) decodeLine(datagram.substr(start, end - start), out);
    start = end + 1;
  }
}

void AtDecoder::decodeLine(std::string_view line, std::vector<AtCommand>& out) {
  if (line.size() < 4 || line.substr(0, 3) != "AT*") {
    reject(AtReject::kNotAtCommand);
    return;
  }
  const std::size_t eq = line.find('=', 3);
  if (eq == std::string_view::npos || eq == 3) {
    reject(AtReject::kNotAtCommand);
    return;
  }
  AtCommand cmd;
  cmd.name.assign(line.substr(3, eq - 3));
  for (char c : cmd.name) {
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_')) {
      reject(AtReject::kNotAtCommand);
      return;
    }
  }
  const ArgSpec* spec = nullptr;
  for (const auto& s : kSpecs) {
    if (cmd.name == s.name) spec = &s;
  }
  if (spec != nullptr) cmd.type = spec->type;

  // Split the rest on commas, honouring quotes (a quoted argument may contain commas). A fixed
  // array: no command has more than 8 fields, so more is a wrong argument count for known commands.
  constexpr std::size_t kMaxFields = 16;
  std::array<std::string_view, kMaxFields> fields;
  std::size_t n_fields = 0;
  bool too_many = false;
  std::string_view rest = line.substr(eq + 1);
  std::size_t field_start = 0;
  bool in_quote = false;
  auto push = [&](std::string_view f) {
    if (n_fields < kMaxFields) fields[n_fields++] = f;
    else too_many = true;
  };
  for (std::size_t i = 0; i < rest.size(); ++i) {
    if (rest[i] == '"') in_quote = !in_quote;
    if (rest[i] == ',' && !in_quote) {
      push(rest.substr(field_start, i - field_start));
      field_start = i + 1;
    }
  }
  if (in_quote) {
    reject(AtReject::kBadArgument);
    return;
  }
  push(rest.substr(field_start));
  // The SDK writes argument-less commands with a trailing comma (at_msgs.h: "AT*FTRIM=%d,"): one
  // empty last field is that comma, not an argument.
  if (n_fields > 1 && fields[n_fields - 1].empty()) --n_fields;
  if (too_many && spec != nullptr) {
    reject(AtReject::kWrongArgumentCount);
    return;
  }

  if (!parseSequence(fields[0], cmd.sequence)) {
    reject(AtReject::kBadSequence);
    return;
  }
  cmd.ints.reserve(n_fields);
  for (std::size_t k = 1; k < n_fields; ++k) {
    const std::string_view f = fields[k];
    if (!f.empty() && f.front() == '"') {
      if (f.size() < 2 || f.back() != '"' || f.substr(1, f.size() - 2).find('"') != std::string_view::npos) {
        reject(AtReject::kBadArgument);
        return;
      }
      cmd.strings.emplace_back(f.substr(1, f.size() - 2));
    } else {
      std::int32_t v = 0;
      if (!parseInt32(f, v)) {
        // Unknown commands may carry arguments we cannot type; keep them out but accept the line.
        if (spec != nullptr) {
          reject(AtReject::kBadArgument);
          return;
        }
        continue;
      }
      cmd.ints.push_back(v);
    }
  }
  if (spec != nullptr) {
    const int n_ints = static_cast<int>(cmd.ints.size());
    const int n_str = static_cast<int>(cmd.strings.size());
    if (n_ints < spec->min_ints || n_ints > spec->max_ints || n_str != spec->strings) {
      reject(AtReject::kWrongArgumentCount);
      return;
    }
  }
  // Sequence rule of the firmware: number 1 resets the counter, otherwise it must increase.
  if (have_last_ && cmd.sequence != 1 && cmd.sequence <= last_) {
    reject(AtReject::kStaleSequence);
    return;
  }
  last_ = cmd.sequence;
  have_last_ = true;
  if (spec == nullptr) {
    ++stats_.unknown_ignored;
    cmd.type = AtType::kOther;
  } else {
    ++stats_.accepted;
  }
  out.push_back(std::move(cmd));
}

}  // namespace ardrone
}  // namespace pf_tracker
