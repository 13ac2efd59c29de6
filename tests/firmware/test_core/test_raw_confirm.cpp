// The raw link's opt-in confirm rule (KIWI_RAW_CONFIRM): motion only on two equal packets in a row.
#include <doctest.h>

#include "raw_fixture.h"

using namespace kiwi;

TEST_CASE("confirm: one motion packet alone moves nothing and does not feed the safety stop") {
  RawFixture f(true);
  f.hal.send({2, 120, 127, 134});
  f.run(1000);
  CHECK(f.targets_are(127, 127, 127));
  CHECK(f.io.holding());
}

TEST_CASE("confirm: two equal motion packets back to back act, through the slew limit") {
  RawFixture f(true);
  f.hal.send({2, 254, 127, 134, 3, 254, 127, 134});  // mode 2 then mode 3: same targets, one reply
  f.run(1000);
  CHECK(f.targets_are(127 + KIWI_RAW_SLEW_STEP, 127, 134));
  CHECK(f.hal.link_out.size() == kRawReplyBytes);
}

TEST_CASE("confirm: a dropped byte, a report or a silence between the two breaks the pair") {
  RawFixture f(true);
  SUBCASE("a junk byte") { f.hal.send({2, 120, 127, 134, 0, 2, 120, 127, 134}); }
  SUBCASE("a report") { f.hal.send({2, 120, 127, 134, 1, 0, 0, 0, 2, 120, 127, 134}); }
  SUBCASE("a target of 255") { f.hal.send({2, 120, 127, 134, 2, 255, 0, 0, 2, 120, 127, 134}); }
  SUBCASE("a silence") {
    f.hal.send({2, 120, 127, 134});
    f.run(20000);
    f.hal.send({2, 120, 127, 134});
  }
  f.run(1000);
  CHECK(f.targets_are(127, 127, 127));
  CHECK(f.io.holding());
}

TEST_CASE("confirm: different targets do not confirm each other; a steady stream acts from its second packet") {
  RawFixture f(true);
  f.hal.send({2, 120, 127, 134, 2, 121, 127, 134});
  f.run(1000);
  CHECK(f.targets_are(127, 127, 127));
  f.hal.send({2, 121, 127, 134});  // equal to the packet just before it
  f.run(1000);
  CHECK(f.targets_are(121, 127, 134));
}

TEST_CASE("confirm: a confirmed stop acts at once") {
  RawFixture f(true);
  f.hal.send({2, 130, 124, 134, 2, 130, 124, 134});
  f.run(1000);
  REQUIRE(f.targets_are(130, 124, 134));
  f.hal.send({2, 127, 127, 127, 2, 127, 127, 127});
  f.run(1000);
  CHECK(f.targets_are(127, 127, 127));
}
