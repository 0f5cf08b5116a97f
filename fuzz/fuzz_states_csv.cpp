// libFuzzer harness: the states CSV of `aerom base-twist` (apps/aerom/io.cpp, parseCsv). Bad input
// must come back as InputError.
#include <cstddef>
#include <cstdint>
#include <string>

#include "../apps/aerom/io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)aerom::app::parseCsv(text, "fuzz.csv");
  } catch (const aerom::InputError&) {
  }
  return 0;
}
