#pragma once
// sin and cos of a few angles at once, inline: Cody-Waite reduction by pi/2 (pi/2 split in a 33-bit head and its
// 53-bit tail, so n * head is exact for |n| < 2^20) and fdlibm's minimax kernels on [-pi/4, pi/4] (error < 1 ulp of
// the kernel). The result differs from libm by at most a few ulp (tests/model/test_arm_kinematics.cpp checks 4 eps
// absolute). |x| above kMaxReduced falls back to std::sin / std::cos. No calls, no branches in the common case:
// the forward kinematics' 7 joint angles are evaluated together instead of 7 sincos calls.
#include <cmath>

namespace cocarry {

constexpr double kFastTrigMaxReduced = 1e5;  // [rad]

inline void fastSinCos(double x, double& s, double& c) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Head = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPio2Tail = 6.07710050650619224932e-11;  // pi/2 - head
  constexpr double kRound = 6755399441055744.0;             // 1.5 * 2^52: adding it rounds to an integer
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03, S3 = -1.98412698298579493134e-04,
                   S4 = 2.75573137070700676789e-06, S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03, C3 = 2.48015872894767294178e-05,
                   C4 = -2.75573143513906633035e-07, C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  if (!(std::abs(x) <= kFastTrigMaxReduced)) {
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  const double n = (x * kTwoOverPi + kRound) - kRound;
  const double r = (x - n * kPio2Head) - n * kPio2Tail;
  const double z = r * r;
  const double ps = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
  const double hz = 0.5 * z;
  const double w = 1.0 - hz;
  const double pc = w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
  // Quadrant n mod 4 (as a double in 0..3): 0 (s, c), 1 (c, -s), 2 (-s, -c), 3 (-c, s).
  const double q = n - 4.0 * std::floor(n * 0.25);
  const bool swap = q == 1.0 || q == 3.0;
  const double ss = swap ? pc : ps, cc = swap ? ps : pc;
  s = q >= 2.0 ? -ss : ss;
  c = (q == 1.0 || q == 2.0) ? -cc : cc;
}

}  // namespace cocarry
