// Mini SSC packet bytes for the Maestro.
#include <doctest.h>

#include "maestro.h"

TEST_CASE("three Mini SSC packets, channels 0-2, targets as given") {
  const uint8_t targets[3] = {0, 127, 254};
  uint8_t out[9];
  REQUIRE(kiwi::build_maestro_packets(targets, out) == 9);
  const uint8_t want[9] = {0xFF, 0, 0, 0xFF, 1, 127, 0xFF, 2, 254};
  for (int i = 0; i < 9; ++i) CHECK(out[i] == want[i]);
}

TEST_CASE("a target of 255 would read as a Mini SSC header: sent as neutral instead") {
  const uint8_t targets[3] = {255, 10, 200};
  uint8_t out[9];
  kiwi::build_maestro_packets(targets, out);
  CHECK(out[2] == 127);
  CHECK(out[5] == 10);
  CHECK(out[8] == 200);
}
