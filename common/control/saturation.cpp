#include "cocarry/control/saturation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "cocarry/util/parse.hpp"

namespace cocarry {

const char* toString(SaturationKind k) {
  switch (k) {
    case SaturationKind::None:
      return "none";
    case SaturationKind::Momentary:
      return "momentary";
    case SaturationKind::Sustained:
      return "sustained";
  }
  return "unknown";
}

void SaturationParams::validate() const {
  const auto pos = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v))
      throw InputError(std::string("saturation ") + name + " must be positive, got " + std::to_string(v));
  };
  pos(static_ratio, "static_ratio");
  pos(sustain_s, "sustain_s");
  pos(clear_s, "clear_s");
}

SaturationJudge::SaturationJudge(const SaturationParams& p, double dt) : p_(p), dt_(dt) {
  p_.validate();
  if (!(dt > 0) || !std::isfinite(dt)) throw InputError("saturation judge dt must be positive");
  // Counted in ticks (a sum of dt would drift by rounding): at least one tick each.
  sustain_ticks_ = std::max(1L, std::lround(p_.sustain_s / dt));
  clear_ticks_ = std::max(1L, std::lround(p_.clear_s / dt));
  reset();
}

void SaturationJudge::reset() {
  saturated_.fill(0);
  gap_.fill(clear_ticks_);  // not saturated for long: the first saturated tick starts a new episode
}

SaturationVerdict SaturationJudge::update(const std::array<bool, kNumArmJoints>& saturated,
                                          const Vector7d& static_ratio) {
  SaturationVerdict v;
  for (int i = 0; i < kNumArmJoints; ++i) {
    if (saturated[i]) {
      // A new episode after a gap of clear_s or more; a shorter gap belongs to the episode.
      if (gap_[i] >= clear_ticks_) saturated_[i] = 0;
      ++saturated_[i];
      gap_[i] = 0;
    } else {
      ++gap_[i];
      if (gap_[i] >= clear_ticks_) saturated_[i] = 0;
      if (saturated_[i] == 0) continue;  // no episode; a gap shorter than clear_s is still in one (momentary)
    }
    // Only a joint saturated on this tick is sustained: the stop acts on the present.
    const bool sustained = saturated[i] && (static_ratio[i] >= p_.static_ratio || saturated_[i] >= sustain_ticks_);
    const SaturationKind k = sustained ? SaturationKind::Sustained : SaturationKind::Momentary;
    const double t = saturated_[i] * dt_;
    if (v.kind == SaturationKind::None || (k == SaturationKind::Sustained && v.kind != SaturationKind::Sustained) ||
        (k == v.kind && t > v.saturated_s)) {
      v.kind = k;
      v.joint = i;
      v.static_ratio = static_ratio[i];
      v.saturated_s = t;
    }
  }
  return v;
}

double PayloadFilter::update(double measured_kg) {
  if (!std::isfinite(measured_kg)) return value_;
  if (!seeded_) {
    value_ = measured_kg;
    seeded_ = true;
  } else {
    value_ += alpha_ * (measured_kg - value_);
  }
  return value_;
}

}  // namespace cocarry
