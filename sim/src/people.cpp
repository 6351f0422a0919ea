#include "cocarry/sim/people.hpp"

#include <cmath>
#include <cocarry/sim_control_t.hpp>
#include <string>
#include <utility>

#include "cocarry/util/parse.hpp"

namespace cocarry::sim {
namespace {

void requireFinite(double v, const std::string& name) {
  if (!std::isfinite(v)) throw InputError(name + ": " + std::to_string(v) + " is not a finite number");
}
void requirePositive(double v, const std::string& name) {
  requireFinite(v, name);
  if (!(v > 0)) throw InputError(name + ": " + std::to_string(v) + " must be > 0");
}
void requireNonNegative(double v, const std::string& name) {
  requireFinite(v, name);
  if (!(v >= 0)) throw InputError(name + ": " + std::to_string(v) + " must be >= 0");
}
void requireRange(double v, double lo, double hi, const std::string& name) {
  requireFinite(v, name);
  if (v < lo || v > hi)
    throw InputError(name + ": " + std::to_string(v) + " must be in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
}

}  // namespace

const char* peopleName(People p) {
  switch (p) {
    case People::None:
      return "none";
    case People::User:
      return "user";
    case People::Demonstrator:
      return "demonstrator";
    case People::UserAndDemonstrator:
      return "user+demonstrator";
    case People::UserFollowing:
      return "user (following)";
  }
  return "?";
}

namespace {
const std::pair<const char*, People> kPeopleOptions[] = {{"none", People::None},
                                                         {"user", People::User},
                                                         {"follow", People::UserFollowing},
                                                         {"demo", People::UserAndDemonstrator}};
}  // namespace

const std::vector<std::string>& peopleOptionNames() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& o : kPeopleOptions) v.push_back(o.first);
    return v;
  }();
  return names;
}

People peopleFromOption(const std::string& name) {
  for (const auto& o : kPeopleOptions)
    if (name == o.first) return o.second;
  std::string known;
  for (const auto& n : peopleOptionNames()) known += (known.empty() ? "" : ", ") + n;
  throw InputError("--people: '" + name + "' is not one of " + known);
}

People peopleFromMessage(int code) {
  switch (code) {
    case sim_control_t::PEOPLE_USER:
      return People::User;
    case sim_control_t::PEOPLE_USER_AND_DEMONSTRATOR:
      return People::UserAndDemonstrator;
    default:
      return People::None;
  }
}

void ScriptConfig::validate() const {
  requireNonNegative(start_delay, "script.start_delay");
  requireRange(lift_height, 0.0, 1.0, "script.lift_height");
  requireRange(carry_dx, -10.0, 10.0, "script.carry_dx");
  requireRange(carry_dy, -10.0, 10.0, "script.carry_dy");
  requireRange(place_dz, -0.1, 0.1, "script.place_dz");
  if (!(place_dz < lift_height))
    throw InputError("script.place_dz: " + std::to_string(place_dz) + " m must be below script.lift_height (" +
                     std::to_string(lift_height) + " m): the object is lowered onto the placing surface");
  requirePositive(lift_duration, "script.lift_duration");
  requirePositive(carry_duration, "script.carry_duration");
  requirePositive(lower_duration, "script.lower_duration");
  requireNonNegative(pause, "script.pause");
}

void PeopleConfig::validate() const {
  requireRange(user_stiffness, 0.0, 1e5, "people.user_stiffness");
  requireRange(user_damping, 0.0, 1e4, "people.user_damping");
  requireRange(user_weight_share, 0.0, 1.0, "people.user_weight_share");
  requireRange(demonstrator_stiffness, 0.0, 1e5, "people.demonstrator_stiffness");
  requireRange(demonstrator_damping, 0.0, 1e4, "people.demonstrator_damping");
  requireRange(timing_variation, 0.0, 0.5, "people.timing_variation");
  requireRange(path_variation, 0.0, 0.2, "people.path_variation");
  requireRange(gain_variation, 0.0, 0.5, "people.gain_variation");
  requireRange(user_follow_delay, 0.0, 1.0, "people.user_follow_delay");
  requireRange(regrasp_peak_rate, 0.05, 20.0, "people.regrasp_peak_rate");
  requireRange(seen_rise_m, 1e-4, 1.0, "people.seen_rise_m");
  requireRange(seen_move_m, 1e-4, 5.0, "people.seen_move_m");
  requireRange(seen_drop_m, 1e-4, 1.0, "people.seen_drop_m");
  requireRange(walk_on_step_m, 0.0, 1.0, "people.walk_on_step_m");
  requireRange(walk_on_dir_speed, 1e-4, 1.0, "people.walk_on_dir_speed");
}

const char* partnerKindName(PartnerKind k) {
  switch (k) {
    case PartnerKind::None:
      return "none";
    case PartnerKind::Lead:
      return "lead";
    case PartnerKind::Stop:
      return "stop";
    case PartnerKind::Release:
      return "release";
    case PartnerKind::Impulse:
      return "impulse";
    case PartnerKind::Push:
      return "push";
  }
  return "?";
}

PartnerKind partnerKindFromName(const std::string& name, const std::string& key) {
  for (PartnerKind k :
       {PartnerKind::Lead, PartnerKind::Stop, PartnerKind::Release, PartnerKind::Impulse, PartnerKind::Push})
    if (name == partnerKindName(k)) return k;
  throw InputError(key + ": '" + name + "' is not a partner behaviour (lead, stop, release, impulse or push)");
}

PartnerKind partnerKindFromCode(int code) {
  if (code < static_cast<int>(PartnerKind::Lead) || code > static_cast<int>(PartnerKind::Push))
    throw InputError("partner behaviour code " + std::to_string(code) + " is not one of sim_control_t PARTNER_*");
  return static_cast<PartnerKind>(code);
}

const char* partnerTimingName(PartnerTiming t) {
  switch (t) {
    case PartnerTiming::Script:
      return "script";
    case PartnerTiming::Seen:
      return "seen";
    case PartnerTiming::Auto:
      break;
  }
  return "auto";
}

PartnerTiming partnerTimingFromName(const std::string& name, const std::string& key) {
  for (PartnerTiming t : {PartnerTiming::Auto, PartnerTiming::Script, PartnerTiming::Seen})
    if (name == partnerTimingName(t)) return t;
  throw InputError(key + ": '" + name + "' is not a timing (auto, script or seen)");
}

void PartnerBehaviour::validate(const std::string& key) const {
  if (kind == PartnerKind::None) throw InputError(key + ".kind: missing (lead, stop, release, impulse or push)");
  if (stage != kStageLift && stage != kStageCarry && stage != kStageLower)
    throw InputError(key + ".stage: " + std::to_string(stage) + " is not lift, carry or lower");
  if (kind == PartnerKind::Lead && stage != kStageCarry)
    throw InputError(key + ".stage: a lead is of the carry, not the " + std::string(stageName(stage)));
  requireRange(at_s, 0.0, 1000.0, key + ".at_s");
  requireRange(duration_s, kind == PartnerKind::Lead ? -1000.0 : 0.0, 1000.0, key + ".duration_s");
  if ((kind == PartnerKind::Stop || kind == PartnerKind::Impulse || kind == PartnerKind::Push) && !(duration_s > 0))
    throw InputError(key + ".duration_s: a " + partnerKindName(kind) + " needs a duration > 0");
  requireRange(pace, 0.6, 1.5, key + ".pace");
  requireRange(curvature, -0.5, 0.5, key + ".curvature");
  requireRange(regrasp_after_s, -1e9, 1000.0, key + ".regrasp_after_s");
  requireRange(force_n, 0.0, 500.0, key + ".force_n");
  for (int i = 0; i < 3; ++i) requireFinite(direction[i], key + ".direction[" + std::to_string(i) + "]");
  if ((kind == PartnerKind::Impulse || kind == PartnerKind::Push) && !(direction.norm() > 1e-9))
    throw InputError(key + ".direction: a zero vector has no direction");
  if (ramp_s >= 0 || !std::isfinite(ramp_s)) requireRange(ramp_s, 0.0, 10.0, key + ".ramp_s");
  if (kind == PartnerKind::Release && regrasp_after_s >= 0 && regrasp_after_s < ramp())
    throw InputError(key + ".regrasp_after_s: " + std::to_string(regrasp_after_s) +
                     " s is before the release is complete (ramp " + std::to_string(ramp()) + " s)");
  if ((kind == PartnerKind::Push || kind == PartnerKind::Impulse) && 2 * ramp() > duration_s)
    throw InputError(key + ".ramp_s: " + std::to_string(ramp()) + " s rise and fall do not fit in duration_s " +
                     std::to_string(duration_s) + " s");
  requireRange(jitter_s, 0.0, 100.0, key + ".jitter_s");
  requireRange(resume_s, 0.0, 100.0, key + ".resume_s");
}

double PartnerBehaviour::ramp() const {
  if (ramp_s >= 0) return ramp_s;
  switch (kind) {
    case PartnerKind::Release:
      return 0.1;
    case PartnerKind::Push:
      return 0.2;
    default:
      return 0.0;
  }
}

Eigen::Vector3d PartnerBehaviour::force() const {
  const double n = direction.norm();
  return n > 0 ? Eigen::Vector3d(force_n * direction / n) : Eigen::Vector3d::Zero();
}

double PartnerBehaviour::startDelay() const {
  if (!(jitter_s > 0)) return at_s;
  Rng rng(seed);
  return at_s + rng.uniform(0.0, jitter_s);
}

void PartnerConfig::validate() const {
  for (std::size_t i = 0; i < behaviours.size(); ++i) behaviours[i].validate("partner[" + std::to_string(i) + "]");
}

bool hasUser(People p) {
  return p == People::User || p == People::UserAndDemonstrator || p == People::UserFollowing;
}
bool hasDemonstrator(People p) {
  return p == People::Demonstrator || p == People::UserAndDemonstrator;
}

Rng::Rng(std::uint64_t seed) : engine_(seed) {}

double Rng::uniform() {
  // 53 random bits -> [0, 1): exact and portable.
  return static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
}

double Rng::uniform(double lo, double hi) {
  return lo + (hi - lo) * uniform();
}

double Rng::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  double u1 = uniform();
  while (u1 <= 0.0) u1 = uniform();
  const double u2 = uniform();
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

ScriptVariation ScriptVariation::draw(const PeopleConfig& cfg, std::uint64_t seed) {
  Rng rng(seed);
  ScriptVariation v;
  // Always draw the same count, so one amplitude set to 0 does not shift the others.
  v.time_scale = 1.0 + cfg.timing_variation * rng.uniform(-1, 1);
  for (int i = 0; i < 3; ++i) v.path_bump[i] = cfg.path_variation * rng.uniform(-1, 1);
  v.user_gain_scale = 1.0 + cfg.gain_variation * rng.uniform(-1, 1);
  v.demonstrator_gain_scale = 1.0 + cfg.gain_variation * rng.uniform(-1, 1);
  return v;
}

CarryScript::CarryScript(const ScriptConfig& cfg, const ScriptVariation& var) : cfg_(cfg), var_(var) {
  cfg_.validate();
}

double CarryScript::stageStart(int stage) const {
  const double k = var_.time_scale;
  const double lift = cfg_.start_delay * k;
  const double carry = lift + (cfg_.lift_duration + cfg_.pause) * k;
  const double lower = carry + (cfg_.carry_duration + cfg_.pause) * k;
  const double done = lower + cfg_.lower_duration * k;
  switch (stage) {
    case kStageLift:
      return lift;
    case kStageCarry:
      return carry;
    case kStageLower:
      return lower;
    case kStageDone:
      return done;
    default:
      return 0.0;
  }
}

double CarryScript::duration() const {
  return stageStart(kStageDone);
}

ScriptTarget CarryScript::at(double t) const {
  const double k = var_.time_scale;
  const double h = cfg_.lift_height;
  const Eigen::Vector3d carry(cfg_.carry_dx, cfg_.carry_dy, 0.0);
  ScriptTarget out;
  if (t < stageStart(kStageLift)) {
    out.stage = kStageIdle;
    return out;
  }
  if (t < stageStart(kStageCarry)) {
    const double T = cfg_.lift_duration * k;
    const double tau = (t - stageStart(kStageLift)) / T;
    out.stage = kStageLift;
    out.offset.z() = h * minimumJerk(tau);
    out.velocity.z() = h * minimumJerkRate(tau) / T;
    return out;
  }
  if (t < stageStart(kStageLower)) {
    const double T = cfg_.carry_duration * k;
    const double tau = (t - stageStart(kStageCarry)) / T;
    const double s = minimumJerk(tau), sd = minimumJerkRate(tau) / T;
    out.stage = kStageCarry;
    out.offset = carry * s + var_.path_bump * std::sin(M_PI * s);
    out.offset.z() += h;
    out.velocity = carry * sd + var_.path_bump * (M_PI * std::cos(M_PI * s) * sd);
    return out;
  }
  const double T = cfg_.lower_duration * k;
  const double tau = (t - stageStart(kStageLower)) / T;
  out.stage = t < stageStart(kStageDone) ? kStageLower : kStageDone;
  // Lowered from the carry height h onto the placing surface place_dz (the start height when 0).
  const double drop = h - cfg_.place_dz;
  out.offset = carry;
  out.offset.z() = cfg_.place_dz + drop * (1.0 - minimumJerk(tau));
  out.velocity.z() = -drop * minimumJerkRate(tau) / T;
  return out;
}

}  // namespace cocarry::sim
