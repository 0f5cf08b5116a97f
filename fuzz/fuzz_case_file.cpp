// libFuzzer harness: the case-file parser (planning.hpp, parsePlanningCase), relative robot paths
// resolved in examples/ (AEROM_EXAMPLES_DIR). Bad input must come back as InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "aerom/planning.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string yaml(reinterpret_cast<const char*>(data), size);
  try {
    (void)aerom::parsePlanningCase(yaml, "fuzz.yaml", AEROM_EXAMPLES_DIR);
  } catch (const aerom::InputError&) {
  }
  return 0;
}
