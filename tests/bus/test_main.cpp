// Runs the bus tests under a 1 GB address-space limit: an LCM decoder that trusted an absurd count would try an
// 8 GB allocation, which this limit turns into a failure the tests see (they also require the rejection to come
// from the wire check, before decode, and peak RSS to stay small).
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cstdio>

#include "rlimit.hpp"

int main(int argc, char** argv) {
#if !defined(__SANITIZE_ADDRESS__)
  rlimit lim{cocarry::test::kAddressSpaceLimit, cocarry::test::kAddressSpaceLimit};
  if (setrlimit(RLIMIT_AS, &lim) != 0) {
    perror("setrlimit(RLIMIT_AS)");
    return 1;
  }
#endif
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  if (ru.ru_maxrss > cocarry::test::kMaxRssKb) {
    std::fprintf(stderr, "FAIL: peak RSS %ld kB > %ld kB: something allocated far more than a message needs\n",
                 ru.ru_maxrss, cocarry::test::kMaxRssKb);
    return 1;
  }
  return rc;
}
