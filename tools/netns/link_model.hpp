#pragma once
// What a lossy, delayed link does to each frame, decided apart from any socket: the model of cocarry-linkem (a
// user-space stand-in for `tc netem`, which this kernel lacks). Deterministic for a seed. No LCM, no clock.
#include <cstdint>
#include <random>

namespace cocarry::netns {

struct LinkParams {
  double delay_us = 0;   // mean one-way delay [us]
  double jitter_us = 0;  // delay is uniform in [delay - jitter, delay + jitter], as netem's default [us]
  double loss = 0;       // long-run fraction of frames lost [-], 0 <= loss < 1
  // Mean length of a run of lost frames [frames]. 0: independent losses (Bernoulli, whose mean run is
  // 1 / (1 - loss)); otherwise a two-state Gilbert model (every frame lost in Bad, none in Good) with
  // P(Bad -> Good) = r = 1 / burst and P(Good -> Bad) = p = loss r / (1 - loss), so that the stationary loss
  // p / (p + r) is `loss` (netem's `loss gemodel p r 100 0`). Must be >= 1 / (1 - loss) when set.
  double burst = 0;
  uint64_t seed = 1;
};

/// Throws std::invalid_argument naming the parameter when out of range (negative, NaN, loss >= 1, jitter > delay,
/// a burst shorter than independent losses give).
void checkLinkParams(const LinkParams& p);

/// One direction of the link.
class LinkModel {
 public:
  explicit LinkModel(const LinkParams& p);
  /// True when the next frame is lost.
  bool lose();
  /// When a frame arriving at `now_us` leaves [us]. Frames keep their order (a Wi-Fi MAC delivers in order; netem
  /// with jitter would reorder): a frame never leaves before the one ahead of it.
  int64_t releaseUs(int64_t now_us);

 private:
  LinkParams p_;
  double p_gb_ = 0, p_bg_ = 1;  // Gilbert transition probabilities
  bool bad_ = false;
  int64_t last_release_us_ = 0;
  std::mt19937_64 rng_;
  std::uniform_real_distribution<double> u01_{0.0, 1.0};
};

}  // namespace cocarry::netns
