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
  pos(yield_speed, "yield_speed");
  pos(recover_accel, "recover_accel");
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
  yielding_.fill(0);
  yield_gap_.fill(clear_ticks_);
  sign_.fill(0);
  for (auto& h : lag_hist_) h.assign(static_cast<size_t>(clear_ticks_ + 1), 0.0);
  hist_n_ = hist_i_ = 0;
}

SaturationVerdict SaturationJudge::update(const SaturationInput& in) {
  SaturationVerdict v;
  const long ring = clear_ticks_ + 1;
  hist_n_ = std::min(ring, hist_n_ + 1);
  const long oldest = (hist_i_ + ring - (hist_n_ - 1)) % ring;  // hist_n_ - 1 ticks before this one
  for (int i = 0; i < kNumArmJoints; ++i) {
    auto& hist = lag_hist_[static_cast<size_t>(i)];
    hist[static_cast<size_t>(hist_i_)] = in.lag[i];
    const double lag_before = hist[static_cast<size_t>(oldest)];
    const bool sat = in.saturated[i];
    // The yield: saturated, and behind the command in the direction the motor pushes (the load pushes the other
    // way). A flip of the torque's sign ends it at once (a swing's alternating pull, the chatter of a motor held
    // at its hard stop); a tick without it is a gap, and a gap of clear_s ends it.
    const int sign = in.tau[i] > 0 ? 1 : (in.tau[i] < 0 ? -1 : 0);
    if (sat && sign != 0 && sign_[i] != 0 && sign != sign_[i]) {
      yielding_[i] = 0;
      yield_gap_[i] = clear_ticks_;
      sign_[i] = 0;
    }
    const bool recovering =
        sign * (in.lag[i] - lag_before) < -p_.recover_accel * dt_ * static_cast<double>(hist_n_ - 1);
    const bool yielding = sat && sign != 0 && sign * in.lag[i] >= p_.yield_speed && !recovering;
    if (yielding) {
      if (yield_gap_[i] >= clear_ticks_) yielding_[i] = 0;
      ++yielding_[i];
      yield_gap_[i] = 0;
      sign_[i] = sign;
    } else {
      ++yield_gap_[i];
      if (yield_gap_[i] >= clear_ticks_) {
        yielding_[i] = 0;
        sign_[i] = 0;
      }
    }
    if (sat) {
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
    const bool sustained = sat && (in.static_ratio[i] >= p_.static_ratio || yielding_[i] >= sustain_ticks_);
    const SaturationKind k = sustained ? SaturationKind::Sustained : SaturationKind::Momentary;
    const double t = saturated_[i] * dt_;
    if (v.kind == SaturationKind::None || (k == SaturationKind::Sustained && v.kind != SaturationKind::Sustained) ||
        (k == v.kind && t > v.saturated_s)) {
      v.kind = k;
      v.joint = i;
      v.static_ratio = in.static_ratio[i];
      v.saturated_s = t;
      v.yielding_s = yielding_[i] * dt_;
    }
  }
  hist_i_ = (hist_i_ + 1) % ring;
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
