#include "cocarry/tools/netns/link_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace cocarry::netns {

void checkLinkParams(const LinkParams& p) {
  auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
  if (!(p.delay_us >= 0)) bad("delay must be >= 0 (got " + std::to_string(p.delay_us) + " us)");
  if (!(p.jitter_us >= 0 && p.jitter_us <= p.delay_us))
    bad("jitter must be in [0, delay] (got " + std::to_string(p.jitter_us) + " us; delay " +
        std::to_string(p.delay_us) + " us)");
  if (!(p.loss >= 0 && p.loss < 1)) bad("loss must be in [0, 1) (got " + std::to_string(p.loss) + ")");
  if (!(p.burst == 0 || (std::isfinite(p.burst) && p.burst >= 1.0 / (1.0 - p.loss) - 1e-12)))
    bad("burst (mean run of lost frames) must be 0 (independent losses) or >= 1 / (1 - loss) = " +
        std::to_string(1.0 / (1.0 - p.loss)) + " (got " + std::to_string(p.burst) + ")");
}

LinkModel::LinkModel(const LinkParams& p) : p_(p), rng_(p.seed) {
  checkLinkParams(p);
  if (p.burst > 0 && p.loss > 0) {
    p_bg_ = 1.0 / p.burst;
    p_gb_ = p.loss * p_bg_ / (1.0 - p.loss);
  }
}

bool LinkModel::lose() {
  if (p_.loss <= 0) return false;
  if (p_.burst <= 0) return u01_(rng_) < p_.loss;
  // The state of this frame: from Bad, leave with p_bg; from Good, enter with p_gb.
  bad_ = bad_ ? !(u01_(rng_) < p_bg_) : (u01_(rng_) < p_gb_);
  return bad_;
}

int64_t LinkModel::releaseUs(int64_t now_us) {
  const double d = p_.delay_us + p_.jitter_us * (2.0 * u01_(rng_) - 1.0);
  last_release_us_ = std::max(last_release_us_, now_us + static_cast<int64_t>(std::llround(d)));
  return last_release_us_;
}

}  // namespace cocarry::netns
