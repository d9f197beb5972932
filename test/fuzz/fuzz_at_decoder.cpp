// libFuzzer harness: any datagram through the AT decoder (the emulator's side of the link). The
// decoder never throws on bad bytes; every accepted command has a known type.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "pf_tracker/core/ardrone/at_command.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static pf_tracker::ardrone::AtDecoder decoder;  // kept across inputs: the sequence rule has state
  const auto commands = decoder.decode(std::string_view(reinterpret_cast<const char*>(data), size));
  for (const auto& c : commands) {
    if (static_cast<int>(c.type) < 0) __builtin_trap();
  }
  return 0;
}
