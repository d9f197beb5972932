// libFuzzer harness: any text through the YAML loaders of the map config, the mocap bodies, the link
// fault schedules and the mocap faults. The only allowed failure is std::invalid_argument (a clear
// error naming what was wrong); any other exception, a crash or a sanitizer report is a finding.
#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "pf_tracker/core/faults/link_faults.hpp"
#include "pf_tracker/core/faults/mocap_faults.hpp"
#include "pf_tracker/core/map/map_config.hpp"
#include "pf_tracker/core/mocap/body_config.hpp"

namespace {
template <typename F>
void expectOnlyInvalidArgument(const char* what, F&& f) {
  try {
    f();
  } catch (const std::invalid_argument&) {
    // the documented rejection
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s threw something else than std::invalid_argument: %s\n", what, e.what());
    __builtin_trap();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  expectOnlyInvalidArgument("parseMapConfig", [&] { pf_tracker::parseMapConfig(text, "/nonexistent"); });
  expectOnlyInvalidArgument("parseLinkFaultSchedule", [&] { pf_tracker::faults::parseLinkFaultSchedule(text, "f"); });
  expectOnlyInvalidArgument("parseMocapFaults", [&] { pf_tracker::faults::parseMocapFaults(text, "f"); });
  YAML::Node root;
  try {
    root = YAML::Load(text);  // the harness's own parse; the loader under test takes a node
  } catch (const YAML::Exception&) {
    return 0;
  }
  expectOnlyInvalidArgument("parseBodies", [&] { pf_tracker::parseBodies(root); });
  return 0;
}
