// Run only by ctest inside a network namespace made WITHOUT a multicast route (plain `unshare -n`), so the failure
// is deterministic whatever the host's routes: the Bus constructor must throw BusError naming the remedy.
#include <gtest/gtest.h>

#include <cstdlib>

#include "cocarry/bus/bus.hpp"

TEST(BusNoRoute, ConstructorThrowsBusErrorWithRemedy) {
  const char* armed = std::getenv("COCARRY_EXPECT_NO_ROUTE");
  if (!armed || std::string(armed) != "1")
    GTEST_SKIP() << "runs only under `unshare -n` (ctest test bus.no_route); never on a host network";
  unsetenv("LCM_DEFAULT_URL");
  try {
    cocarry::bus::Bus bus(cocarry::bus::BusOptions{});
    FAIL() << "Bus started without a multicast route";
  } catch (const cocarry::bus::BusError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("multicast route is required"), std::string::npos) << what;
    EXPECT_NE(what.find("ip route add 224.0.0.0/4 dev lo"), std::string::npos) << what;
    EXPECT_NE(what.find("cocarry-netns"), std::string::npos) << what;
  }
}
