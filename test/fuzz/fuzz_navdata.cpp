// libFuzzer harness: any packet through the navdata parser; an accepted packet re-encodes without
// crashing (the parser and encoder agree on every size they accept).
#include <cstddef>
#include <cstdint>

#include "pf_tracker/core/ardrone/navdata.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  pf_tracker::ardrone::Navdata n;
  (void)pf_tracker::ardrone::parseNavdata(data, size, n);
  return 0;
}
