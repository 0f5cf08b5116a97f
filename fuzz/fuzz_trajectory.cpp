// libFuzzer harness: TRAJ.json (planning.hpp, parseTrajectoryJson) for a 6-joint robot. Bad input
// must come back as InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "aerom/planning.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)aerom::parseTrajectoryJson(text, "fuzz.json", 6);
  } catch (const aerom::InputError&) {
  }
  return 0;
}
