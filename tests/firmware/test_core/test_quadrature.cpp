// Every transition of the 4x quadrature decoder, both directions, and the illegal ones.
#include <doctest.h>

#include "quadrature.h"

using kiwi::QuadratureDecoder;

// Gray sequence, A leading B: (A,B) = 00, 10, 11, 01.
static const uint8_t kA[4] = {0, 1, 1, 0};
static const uint8_t kB[4] = {0, 0, 1, 1};

TEST_CASE("forward: every step of the Gray sequence counts +1, from every start") {
  for (int start = 0; start < 4; ++start) {
    QuadratureDecoder d;
    d.reset(kA[start], kB[start]);
    for (int i = 1; i <= 40; ++i) d.update(kA[(start + i) % 4], kB[(start + i) % 4]);
    CHECK(d.count() == 40);
    CHECK(d.illegal() == 0);
  }
}

TEST_CASE("reverse: every step counts -1, from every start") {
  for (int start = 0; start < 4; ++start) {
    QuadratureDecoder d;
    d.reset(kA[start], kB[start]);
    for (int i = 1; i <= 40; ++i) d.update(kA[(start + 400 - i) % 4], kB[(start + 400 - i) % 4]);
    CHECK(d.count() == -40);
    CHECK(d.illegal() == 0);
  }
}

TEST_CASE("all 16 transitions: +1, -1, 0 or illegal") {
  for (int from = 0; from < 4; ++from) {
    for (int to = 0; to < 4; ++to) {
      QuadratureDecoder d;
      d.reset(kA[from], kB[from]);
      d.update(kA[to], kB[to]);
      const int diff = (to - from + 4) % 4;
      CAPTURE(from);
      CAPTURE(to);
      if (diff == 0) {
        CHECK(d.count() == 0);
        CHECK(d.illegal() == 0);
      } else if (diff == 1) {
        CHECK(d.count() == 1);
      } else if (diff == 3) {
        CHECK(d.count() == -1);
      } else {
        CHECK(d.count() == 0);
        CHECK(d.illegal() == 1);
      }
    }
  }
}

TEST_CASE("direction reversal mid-way and a missed edge") {
  QuadratureDecoder d;
  d.reset(0, 0);
  d.update(1, 0);
  d.update(1, 1);
  d.update(1, 0);  // back
  CHECK(d.count() == 1);
  d.update(0, 1);  // jumped two states: illegal, not counted
  CHECK(d.count() == 1);
  CHECK(d.illegal() == 1);
  d.update(0, 0);  // decoding resumes from the new state
  CHECK(d.count() == 2);
}
