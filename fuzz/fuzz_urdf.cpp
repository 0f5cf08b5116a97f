// libFuzzer harness: the URDF loader (kinematics/urdf.hpp). Bad input must come back as
// RobotLoadError; anything else escaping (or a sanitizer report) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "aerom/kinematics.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    (void)aerom::loadRobotUrdfString(xml, "fuzz.urdf");
  } catch (const aerom::RobotLoadError&) {
  }
  return 0;
}
