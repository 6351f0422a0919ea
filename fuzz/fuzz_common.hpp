#pragma once
// Shared by the fuzz targets: a failed invariant aborts (libFuzzer and the replay driver both report it with the
// input that caused it).
#include <cstdio>
#include <cstdlib>

#define COCARRY_FUZZ_CHECK(cond, msg)                                                                  \
  do {                                                                                                 \
    if (!(cond)) {                                                                                     \
      std::fprintf(stderr, "fuzz invariant failed: %s (%s:%d): %s\n", #cond, __FILE__, __LINE__, msg); \
      std::abort();                                                                                    \
    }                                                                                                  \
  } while (0)
