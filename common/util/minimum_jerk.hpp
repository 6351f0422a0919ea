#pragma once
// The minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 on tau in [0, 1] (clamped outside) and its rate
// ds/dtau: the simulated people's motions, the demonstrations' segmentation and the reproduction's resume ramp.

namespace cocarry {

inline double minimumJerk(double tau) {
  if (tau <= 0) return 0;
  if (tau >= 1) return 1;
  return tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
}

inline double minimumJerkRate(double tau) {
  if (tau <= 0 || tau >= 1) return 0;
  return 30 * tau * tau * (1 - tau) * (1 - tau);
}

}  // namespace cocarry
