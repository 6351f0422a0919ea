#pragma once
#include <array>
// Reproduction of the demonstrated co-carrying task from learned models (the paper's section III-C):
//  - lifting and lowering: admittance in the vertical axis only, driven by the measured force plus the learned
//    demonstrator force f_s(z) (learning::ImpedanceModel: the biased form of eq. (9) by default, the model's
//    impedance_form); horizontal position held. z is taken in
//    the stage's frame (option vertical_stage_frame): the height relative to where this stage began, plus the
//    demonstrations' mean start height, so a lowering that begins a few mm off the demonstrated carry height
//    (the lift stops within tolerance_z of its target) meets the demonstrated force profile, not its steep edge;
//  - carrying: GMR from horizontal position to horizontal velocity, as the paper (option: the horizontal axes also
//    compliant to the user's pull), vertical position held;
//  - stage switching when the flange reaches the stage's target (mean end point of the demonstrations; for carrying
//    also when it has passed the target along the demonstrated direction) and has come to rest there (as the
//    demonstrations' segments end where their motion settles), or when
//    the stage has run as long as the longest demonstration of it (times `timeout_factor`).
#include <optional>
#include <vector>

#include "cocarry/control/whole_body_controller.hpp"
#include "cocarry/learning/anomaly.hpp"
#include "cocarry/learning/gmr.hpp"
#include "cocarry/learning/stiffness.hpp"
#include "cocarry/learning/tp_carry_gmr.hpp"
#include "cocarry/learning/tpgmm.hpp"

namespace cocarry {

/// The reproduction's stages: util/vocabulary.hpp's (named by stageName).
constexpr Stage kReproNone = kStageIdle, kReproLift = kStageLift, kReproCarry = kStageCarry, kReproLower = kStageLower,
                kReproDone = kStageDone;
/// Kept for callers not yet moved to stageName (util/vocabulary.hpp), which it is.
inline const char* reproStageName(int stage) {
  return stageName(stage);
}

struct ReproductionParams {
  // Lift/lower target reached when within this [m]. 1 mm: the demonstrations' segments end where their motion has
  // settled (lfd/segmentation.hpp), and a stage that ends 3 mm early cuts the slowest 0.5-1 s of the lowering, so
  // the reproduction's normalised time ran ahead of theirs and its force profile read as lagging them (lowering force
  // MAE at 2 kg 9.2 % with 3 mm, 5.1 % with 1 mm, on the same demonstrations: docs/parameters.md, session 19).
  double tolerance_z = 0.001;
  double tolerance_xy = 0.02;   // carry target reached when within this of it, or along start -> target [m]
  double settle_speed = 0.005;  // ... and the stage's motion (|z'|, |(x', y')|) slower than this [m/s]; 0: no wait
  double timeout_factor = 1.0;  // stage time-out = factor * longest demonstration of the stage
  bool carry_compliant = true;  // GMR plus horizontal admittance to the user's pull (position->velocity GMR alone
                                // gives ~0 velocity at the demonstrations' resting start: the carry barely begins)
  /// Carry GMR query-input noise [m] (learning::WeightOptions::input_noise_std): a few demonstrations of one path
  /// give components ~1 mm thin across it, and plain GMR then turns a centimetre of sideways offset into a multiple
  /// of the demonstrated speed. Of the order of the demonstrations' spread across the path.
  double carry_input_noise = 0.02;
  /// Lift/lower impedance queried at z - z_stage_start + model.start.z (and reached at model.target.z in that
  /// frame). The lift stops within tolerance_z of its target, so the carry and the lowering may run a mm or more off
  /// the demonstrated height, where the demonstrated lowering force is steep (newtons per mm): in the stage's frame the
  /// lowering meets the demonstrated force profile, not its edge.
  bool vertical_stage_frame = true;
  /// Carry GMR queried at (x, y) - (x, y)_stage_start + model.start (and its target shifted alike). The
  /// demonstrators' lift drags the compliant flange along the path before the carry begins; the reproduction's
  /// lift, horizontally held, does not, so queried at the absolute position the position->velocity GMR would start
  /// behind the demonstrated start and creep.
  bool carry_stage_frame = true;

  // Following the partner (docs/partner.md). false: the carry's pace is GMR's alone (the fixed timetable of the
  // demonstrations, kept for comparison).
  bool follow = false;
  double follow_force_ref = 10.0;  ///< force along the path that doubles (or stops) the carry's pace [N]
  double follow_rate_max = 2.0;    ///< pace bound relative to the demonstrations [-]
  double follow_tau = 0.1;         ///< pace estimate's time constant [s]
  double follow_ti = 0.0;          ///< integral time of the pace law [s]; 0: proportional only
  /// The far end's lead along the carry (pivot encoder: object_length times the object's axis, against its heading
  /// as the carry began) that doubles (behind: stops) the pace, as follow_force_ref of force does [m]; 0: off.
  /// Through the pivot grasp a partner's holding back across the object turns it and never reaches the flange.
  double follow_lag_ref = 0.1;
  /// ... plus this many seconds of the lead's rate (its change over follow_lag_rate_window_s): the partner's speed
  /// relative to the robot's, which slows (hurries) the robot as the lag begins to build, before it has built up.
  /// It is zero while the partner keeps pace, however far the far end stands off, so a lasting offset (a re-grasp a
  /// few cm back) slows nothing, as an integral term did (it deadlocked the 3 kg sequence). [s]; 0: off.
  double follow_lag_td = 2.0;
  double follow_lag_rate_window_s = 0.25;  ///< [s], at most 0.25
  // Detection and reactions.
  bool monitor = false;  ///< score, classify and react (calibrated models); off until measured end to end
  learning::HysteresisParams hysteresis;
  learning::TaskAnomalyOptions scorer;
  /// Also raise events on the NLL of (position, force) under the stage GMM (ratio 1 + NLL - nll_threshold). Off by
  /// default: the joint density of a few demonstrations is a few newtons wide in force, and the reproduction's
  /// support (the admittance's, not the demonstrator's hand) sits tens of nats outside it on a normal lift while the
  /// GMR residual stays near 1.5 sigma (docs/partner.md, "Measured"). The NLL is published either way.
  bool nll_events = false;
  /// Stages whose score raises events (the score is published in every stage; capacity_exceeded is a torque rule
  /// and acts in every stage). Default the carry only: on the lift the support residual of a normal reproduction
  /// reached 4.5 sigma against the calibrated 4 (the reproduction lifts slower than the demonstrations at the same
  /// height and the admittance's inertia term is not in the support model), a false partner_released.
  bool monitor_lift = false, monitor_carry = true, monitor_lower = false;
  /// The pivot encoder's swing rules (a push, a stumble: the far end thrown sideways) also in the lowering, whatever
  /// monitor_lower says (since session 21: a stumble that came as the carry ended was raised by nothing). Not in the
  /// lift, where a release's swing begins before its fall is seen (there: lift_swing_events).
  bool lower_swing_events = true;
  /// ... and in the lift, on the far end's swing *across* the object only (since session 22: a 60 N stumble 2-3 s
  /// into the lift was raised by nothing, the far end thrown at 1.2-1.4 m/s). A released end swings down in the
  /// vertical plane through the object's axis, which has no part across it (measured: with the whole horizontal swing
  /// the releases of the partner suite's lift cases at 1, 3 and 5 kg were named partner_released too; the
  /// restriction is the margin that keeps a release a release).
  bool lift_swing_events = true;
  /// In the lift and the lowering when their score raises nothing (monitor_lift / monitor_lower off): the score's
  /// horizontal part alone raises events, at this multiple of the stage's threshold (since session 22: a push along
  /// the object, which the pivot passes whole to the flange and which swings nothing, was raised by nothing there).
  /// The support part is what keeps the score off there; the horizontal part of normal and led reproductions reached
  /// 3.2 sigma in the lowering (3 kg, a partner leading at pace 0.6) against the stage's threshold of 4: at 2, a push
  /// along the object is raised from ~2 x 4 x 2 N (the spread's floor) = 16 N. 0: off [-].
  double outside_horizontal_margin = 2.0;
  double stop_rate = 0.2;      ///< following: pace below this mid-carry for stop_detect_s is partner_stopped [-]
  double stop_detect_s = 0.1;  ///< [s]
  double stop_speed = 0.02;    ///< fixed timetable: flange slower than this against the partner's force [m/s]
  /// ... of at least this along the path [N]: a partner following the robot holds back with under 0.8 N (normal
  /// reproductions, RELIABILITY.md), a stopped one with 4-6 N through the pivot grasp. Without it the stop rule held
  /// on the robot's own stillness after its stop reaction, a deadlock.
  double stop_force_n = 3.0;
  double impulse_force_n = 40.0;  ///< horizontal force at or above this is an impulse, below it a push [N]
  /// ... or one that rose at least this fast while the score went over (a stumble is sudden; through the pivot
  /// grasp only a third of a 60 N stumble reaches the flange, in ~20 ms: ~450 N/s; a push ramped in 0.2 s to the
  /// same force rises ten times slower) [N/s]
  double impulse_rate_n_s = 200.0;
  /// The rise is measured from the smallest horizontal force in this window before the score went over (since
  /// session 22; before, from the tick before it). A stumble's spike at the flange reaches its peak in ~10 ms: where
  /// the threshold is near that peak (the horizontal score outside the carry, at 2x: ~16 N) the force on the tick
  /// before the crossing was already ~15 N, and a 60 N stumble in the 4 kg lift was named a push first. At most
  /// 0.25 s [s].
  double impulse_rise_window_s = 0.05;
  double impulse_max_s = 0.5;  ///< an impulse lasting longer is a push [s]
  /// A push, or an impulse that lasts past impulse_max_s (not a sudden one), whose horizontal force at the flange
  /// points along the carry's learned direction (the GMR velocity here), within this cosine, is the partner leading,
  /// pulling the robot on: no event, the carry goes on and the partner's pace is followed (the score's
  /// classification; a push raised by the pivot encoder's swing rule is not renamed). As a push, it had held the robot
  /// against them to the end (a fast partner after a stall of the loop). Above 1: every such force is a push [-].
  double push_lead_cos = 0.9;
  /// Pivot encoder: a swing (the far end moving relative to the grasp) that accelerates at this or more is a
  /// stumble, partner_impulse, whatever the force at the flange [m/s^2]. The partner's hand is overdamped (D / K
  /// ~0.13 s, m_far / D <= 0.04 s up to 5 kg), so the far end moves at about (F - K x) / D: a force step F (a
  /// stumble) takes the swing to ~F / D within the encoder's filter and window (~0.07 s), 60 N: 18.5 / 15.3 / 12.4
  /// m/s^2 measured at 1 / 3 / 5 kg; a push ramped in over ramp_s accelerates it at most F / (D ramp_s), 30 N over
  /// 0.2 s: 2.4-2.7 m/s^2. The geometric middle (tests/control/test_partner.cpp checks the margin on the model over
  /// payloads and hand gains). Through the pivot grasp the flange force is no such witness: it carries
  /// the object's inertia (its peak falls with the payload) and the robot's own reaction, so with the encoder a
  /// push raised by the swing is renamed an impulse by this rule or by impulse_force_n, not by impulse_rate_n_s.
  double impulse_swing_accel = 6.0;
  double capacity_ratio = 0.95;       ///< |tau| / limit at or above this is capacity_exceeded [-]
  double capacity_clear_ratio = 0.9;  ///< ... and below this for hysteresis.off_ticks clears it [-]
  /// The vertical admittance damping Psi_z (AdmittanceParams::psi.z()): support = -f_z + Psi_z z' [N s/m].
  double support_damping = 400.0;
  double hold_stiffness = 200.0;  ///< virtual spring to the held position in the admittance [N/m]
  /// Lift and lowering (the height compliant, moved by the learned force): a reaction's hold (a release's only while
  /// the arm has torque margin: see ReproductionPolicy's release reaction) also brakes the admittance's vertical
  /// velocity with this damping, added to Psi_z. Without it the hold's spring alone leaves the velocity to decay with
  /// Lambda_z / Psi_z = 200 / 400 = 0.5 s: a robot lowering at 0.025 m/s took 0.52 s after a detected stop to come
  /// under 0.01 m/s. With 1600: Lambda_z / (Psi_z + 1600) = 0.1 s [N s/m].
  double hold_damping = 1600.0;
  double return_stiffness = 100.0;  ///< push / impulse: spring back to where it began [N/m]
  double force_bound = 30.0;        ///< push / impulse: horizontal force passed to the admittance [N]
  double descent_speed = 0.05;      ///< controlled descent (released without margin, capacity) [m/s]
  double safe_height = 0.05;        ///< descent ends this far above the lift's start height [m]
  /// After an event clears, the stage's feed-forward comes back over this time (minimum jerk from 0): restarting
  /// at full speed at once shook the object enough (its inertia at the flange, about 9 N) to raise the event
  /// again, a stop-go cycle [s].
  double resume_s = 1.5;
  /// After the controller's own stop on stale inputs and its restart (or a wrench estimate late by more than
  /// ControllerParams::monitor_settle_wrench_lag_s), no event is raised for this long (a current one goes on): the stop
  /// and restart jerk the object, and the flange force's transient is the robot's, not the partner's. A 26 ms stall of
  /// the real-time loop (under the 100 ms stale fault, over the controller's 20 ms stale-input stop) put 21 N on the
  /// flange for 50 ms, named partner_impulse; its hold against a leading partner then held partner_pushing for the rest
  /// of the run (partner.lead0.6_realtime, once in three suites) [s].
  double restart_settle_s = 0.15;
  /// A stop's feed-forward goes to zero over this (minimum jerk): zeroed at once, the box's inertia at the flange
  /// (1 kg: a 5-sigma support residual) was named a release [s].
  double stop_ramp_s = 0.2;
  // Pivot encoder rules (docs/partner.md, "Pivot encoder"): with the encoder fitted and the object's length given,
  // the far end's motion is known, p_far = x + L a (a: the object's axis from the encoder). Through the pivot
  // grasp a stopped or pushing partner turns the object about the grasp and the force hardly changes; the far end's
  // motion shows it at once.
  /// Grasp -> far end (where the partner holds) [m]; 0: the encoder rules are off.
  double object_length = 0.0;
  double encoder_tau = 0.02;       ///< low-pass time constant of the encoder's axis [s]
  double encoder_window_s = 0.05;  ///< far-end velocity: difference over this window [s]
  /// Stopped: mid-carry the far end's speed across the object below this fraction of the grasp's ...
  double stop_far_ratio = 0.25;
  /// ... while the grasp moves across it and GMR expects at least this speed [m/s] (GMR expects none at the
  /// demonstrations' resting ends).
  double stop_expect_speed = 0.02;
  /// ... and only after the far end stopped abruptly: its speed across the object fell by this much per second
  /// (a stop: ~1 m/s^2; a partner arriving at their goal slows over seconds, ~0.02 m/s^2) [m/s^2]. The stop then
  /// lasts until the far end moves across the object at stop_expect_speed / 2 again (the partner walks on).
  double stop_decel = 0.3;
  /// The lowering's stop rule is armed by the same deceleration or, the far end slower there (0.02-0.04 m/s
  /// mid-lowering: its stop decelerates it at ~0.3 m/s^2), when its vertical speed fell by at least this fraction
  /// between the encoder's two windows, from at least stop_expect_speed / 2 (a partner lowering with the robot
  /// changes speed over seconds) [-]
  double stop_drop_ratio = 0.5;
  /// The lift has the lowering's stop rule too, upwards: the grasp rises at stop_expect_speed or faster while the far
  /// end, level with it or below, stopped abruptly and stands (the partner stopped lifting their end). Without it a
  /// stop in the lift went unnamed and the robot lifted its end alone (docs/partner.md "Outside the carry").
  bool lift_stop_rule = true;
  /// The slow stop rule, for a robot moving too slowly for the rule above (the carry's first and last fifth: under
  /// ~0.03 m/s the far end's speed over the encoder's 25 ms windows is within its noise, and a stop there was named
  /// 0.9-1.3 s late, or never): displacements over two windows of stop_slow_window_s instead of speeds. The far end
  /// moved across the object in the earlier window at stop_expect_speed / 2 or faster and its displacement fell by
  /// stop_drop_ratio in the later one (arms it); then the grasp moving stop_slow_travel_m across the object in a
  /// window while the far end moves under stop_far_ratio of that is the stop, wherever GMR expects at least
  /// stop_slow_expect_speed (the carry's whole length, its resting ends excepted) [s].
  double stop_slow_window_s = 0.1;
  double stop_slow_travel_m = 0.001;      ///< [m]
  double stop_slow_expect_speed = 0.005;  ///< [m/s]
  /// Once the robot stands for a stopped partner (the grasp no longer moving, so the rules above cannot hold), the
  /// stop lasts until the far end has come this far from where it stood: the partner walks (or lowers) on [m].
  double stop_walk_on_m = 0.02;
  /// ... or their end has moved at half of stop_expect_speed or faster for this long [s].
  double stop_walk_on_s = 0.1;
  /// Following the partner's lowering: the robot's end may go this far below the partner's (the far end's height over
  /// the grasp, from the pivot encoder, against its level as the carry began) before the robot waits for them;
  /// over the next lower_lead_ramp_m the learned lowering force blends into a hold there, and the lowering's clock
  /// stops while it waits. A partner slower than the robot into the lowering (a slow lead) then sets its pace, and a
  /// robot lowering its end alone tilts the object at most this much. 0: off [m].
  double lower_lead_m = 0.02;
  double lower_lead_ramp_m = 0.01;  ///< [m]
  /// ... the partner's level it goes by is the far end's height over the grasp when the carry has come this far (its
  /// phase), not as it began, where a stop or re-grasp late in the lift can leave their end below [-].
  double lower_level_phase = 0.1;
  /// Pushing: the far end's horizontal speed relative to the grasp at or above this (the object turned about the
  /// grasp) [m/s]: a stopped partner turns it at the robot's speed across the object (<= 0.05 m/s here), a 30 N push
  /// at ~0.3 m/s.
  double push_swing_speed = 0.1;
  /// The partner leading through the swing (pivot encoder): a swing that carries the far end ahead across the object
  /// towards the carry's side, while the flange is pulled forward along the object (towards the carry's along-object
  /// side) with at least this, is the partner pulling their end on ahead of the robot: their force lies between the
  /// object's axis and its normal on the carry's side (the pivot passes the along-object part to the flange, the
  /// across part turns the object). No event; the lead lasts while that pull stays over half of this or the far end
  /// has not swung back to within push_lead_return_m of where the lead began, and a swing or a raised score while it
  /// lasts is the lead's (one classification per disturbance). A push across the object (no pull along it), or one
  /// whose swing or pull points back, is still partner_pushing; a stumble's swing (impulse_swing_accel) or
  /// impulse_force_n still names partner_impulse. Infinite: off [N].
  double push_lead_force_n = 2.0;
  double push_lead_return_m = 0.005;  ///< [m] (above)
  /// Released: the far end falling relative to the grasp at this speed or faster [m/s] (a partner lowering their
  /// end walks at <= 0.05 m/s; a released end falls at ~1.5 g) ...
  double release_fall_speed = 0.25;
  /// ... and the release lasts until the far end is back within this of its height relative to the grasp at the
  /// carry's start (the partner has re-grasped and lifted it) and the score has cleared [m].
  double release_level_m = 0.03;
  /// ... that height is taken as a stage begins, once the far end has been at rest relative to the grasp
  /// (vertically under level_settle_speed) for level_settle_s, and not while a release lasts: a carry that began
  /// while a re-grasped 5 kg box still bounced took its level 6.6 cm off (then, settled for one tick only: 9.8 cm, at
  /// the bounce's top), and the release that followed never ended, the partner holding their end level [m/s, s].
  double level_settle_speed = 0.05;
  double level_settle_s = 0.2;
  /// TP carry: the product is rebuilt when the goal has moved more than this since the last build [m].
  double tp_rebuild_m = 1e-3;
  /// TP carry time-out when there is no single-frame carry model to take the duration from [s].
  double tp_carry_timeout_s = 30.0;
  /// TP carry's approach floor (docs/goals.md): from progress tp_approach_from along start -> goal on (blended in
  /// by a smoothstep up to progress 1), the velocity's component towards the goal is raised to at least
  /// min(tp_approach_gain * distance, tp_approach_speed) where the position-driven GMR gives less. The GMR alone
  /// slows to a creep 15-20 cm before the goal (its components' velocity falls off faster than the demonstrations'
  /// minimum-jerk end) and stalls off a re-targeted path (measured 5.4 cm beside a jumped goal). 0 gain: off.
  double tp_approach_gain = 0.5;    // [1/s]
  double tp_approach_speed = 0.02;  // [m/s]
  double tp_approach_from = 0.5;    // [-]
  /// Single-frame carry's end envelope (since session 20): the feed-forward's component along the demonstrated
  /// start -> target direction is at most carry_end_gain x the distance left to the target along it (none once
  /// past it), the vector scaled so GMR keeps its direction. GMR is no attractor: near and beyond the data's end its
  /// last components keep a few mm/s, so a carry that arrived crept past its target at 6-8 mm/s, over settle_speed,
  /// until its time-out (the short scenario: 1.6 cm past, 3 s longer than the demonstration that ended first). A
  /// minimum-jerk carry of duration T moves at about 3 / ((1 - s) T) times its remaining distance in its last part
  /// (s its phase), so 2 / s binds only in its last 3-6 % (T = 50 / 25 s). 0: off [1/s].
  double carry_end_gain = 2.0;
  void validate() const;
};

/// The carry's pace from the interaction force: rate -> clamp(1 + f_along / force_ref, 0, rate_max), first-order
/// with time constant tau; f_along is the measured force along the learned direction (the partner pulling ahead
/// > 0, holding back < 0).
/// With an integral time ti > 0 the pace also integrates the force (a PI law on the interaction force):
///   base <- clamp(base + dt f_along / (force_ref ti), 0, rate_max),   target = clamp(base + f_along / force_ref, ...)
/// so a partner who keeps their own pace is matched with no steady force (the proportional law alone keeps
/// force_ref (1 - pace) on them), and one who stops and holds back brings the pace to zero.
class PhaseEstimator {
 public:
  PhaseEstimator(double force_ref, double rate_max, double tau, double dt, double ti = 0.0);
  double update(double f_along);
  double rate() const { return rate_; }
  void reset(double rate = 1.0) {
    rate_ = rate;
    base_ = rate;
  }

 private:
  double force_ref_, rate_max_, alpha_, dt_, ti_;
  double rate_ = 1.0, base_ = 1.0;
};

/// Partner events (task_status_t EVENT_*), named by partnerEventName.
enum PartnerEvent : int {
  kEventNone = 0,
  kEventStopped = 1,
  kEventReleased = 2,
  kEventImpulse = 3,
  kEventPushing = 4,
  kEventCapacity = 5,
};
const char* partnerEventName(int event);

/// What the classifier sees at one tick.
struct MonitorInput {
  double ratio = 0;                ///< anomaly score / threshold (residual and NLL, the larger) [-]
  double support_residual = 0;     ///< signed, > 0: more support needed than learned [sigma]
  double horizontal_residual = 0;  ///< [sigma]
  double horizontal_force = 0;     ///< |f_xy| [N]
  /// cosine between f_xy and the carry's learned direction at the flange (0 outside the carry or at rest) [-]
  double force_along_carry = 0;
  double torque_ratio = 0;        ///< [-]
  bool stopped = false;           ///< the stop rule holds (far end, or pace or speed against force) this tick
  bool far_end_falling = false;   ///< encoder: the far end falls (a release)
  bool far_end_swinging = false;  ///< encoder: the object turns fast about the grasp (a push)
  double swing_accel = 0;         ///< encoder: the far end's horizontal acceleration relative to the grasp [m/s^2]
  bool far_end_level = true;      ///< encoder: the far end is at its carry height (true without an encoder)
  /// encoder: far_end_level is measured (a level was taken in this stage); the score then names a release only
  /// once the far end has left its level or falls: the encoder sees the partner still holding their end
  bool far_end_level_known = false;
  /// encoder: the partner leads through the swing (ReproductionParams::push_lead_force_n): a swing or a raised score
  /// while this holds is the lead's, not an event
  bool partner_leading = false;
  /// encoder: the far end swings back towards where the last swing began, still turned from there by more than
  /// ReproductionParams::push_lead_return_m: that disturbance ending, not a new swing (the swing rule names nothing)
  bool swing_returning = false;
};

/// The event state machine: the score's hysteresis raises and clears; the event is classified when raised (and an
/// impulse that lasts becomes a push); capacity and stop have their own rules. One event at a time, capacity first.
class PartnerMonitor {
 public:
  PartnerMonitor(const ReproductionParams& p, double dt);
  int update(const MonitorInput& in);
  int event() const { return event_; }
  double eventTime() const { return event_t_; }  ///< time since the event began [s]

 private:
  ReproductionParams p_;
  double dt_;
  learning::HysteresisDetector score_, capacity_, falling_, swinging_;
  int event_ = kEventNone;
  bool by_encoder_ = false;       // the current pushing event was raised by the encoder rule (a score may rename it)
  bool push_swung_ = false;       // ... or was, and the score confirmed it: the encoder saw the object swing
  bool release_latched_ = false;  // a release began and has not ended (capacity may have preempted it)
  // The swing or raised score in progress was classified the partner leading (MonitorInput::partner_leading, or the
  // score's lead cone): not classified again until both are quiet.
  bool lead_ = false;
  bool returning_ = false;  // the raised swing is the far end coming back (MonitorInput::swing_returning)
  double event_t_ = 0, stop_t_ = 0;
  int stop_clear_ = 0;
  int over_ticks_ = 0;                // consecutive ticks with the ratio at or over 1
  double rise_from_f_ = 0.0;          // the smallest |f_xy| in the rise window before those [N]
  int rise_ticks0_ = 1;               // ... that many ticks before the first of them
  std::array<double, 256> f_ring_{};  // |f_xy| of the last ticks (the rise window) [N]
  size_t f_head_ = 0, f_count_ = 0, f_window_ = 1;
};

/// The learned models of the three stages (any may be missing; the policy then refuses to start that stage).
struct StageModels {
  std::optional<learning::GmmModel> lift, carry, lower;
  /// Optional task-parameterised carry (frames: start, goal; docs/goals.md). Used instead of `carry` while a goal
  /// is set (ReproductionPolicy::setGoal); `carry` (if any) then only gives the stage time-out.
  std::optional<learning::TpGmmModel> carry_tp;
  bool complete() const { return lift && (carry || carry_tp) && lower; }
};

class ReproductionPolicy : public TaskPolicy {
 public:
  /// Throws learning::ModelError if a model lacks what its stage needs (stiffness, index sets).
  ReproductionPolicy(const StageModels& models, const ReproductionParams& p);
  void start(const PolicyInput& in) override;
  PolicyOutput update(const PolicyInput& in) override;
  int stage() const { return stage_; }
  int event() const { return monitor_ ? monitor_->event() : kEventNone; }
  /// The carry's goal (placing point, task frame [m]; final heading [rad] if known, else the direction of approach
  /// from the carry's start). With a TP carry model the carry heads there: the goal frame follows every call (the
  /// caller smooths a moving goal: control/goal_tracker.hpp), the product of the frames' Gaussians is rebuilt when
  /// the goal has moved more than tp_rebuild_m (learning/tp_carry_gmr.hpp: no allocation).
  void setGoal(const Eigen::Vector3d& goal, double heading, bool heading_known);
  void clearGoal() { has_goal_ = false; }
  bool usesTpCarry() const { return models_.carry_tp.has_value() && has_goal_; }

 private:
  void rebuildTpCarry();
  /// The TP carry's approach floor (ReproductionParams::tp_approach_*) applied to the GMR velocity v at x.
  void approachFloor(const Eigen::Vector2d& x, Eigen::Vector2d& v) const;
  double tpCarryTimeout() const;  // TP carry stage time-out [s]
  void enter(int stage, const PolicyInput& in);
  StageModels models_;
  ReproductionParams p_;
  std::optional<learning::ImpedanceModel> lift_force_, lower_force_;
  std::optional<learning::Gmr> carry_gmr_;
  int stage_ = kReproNone;
  double stage_start_t_ = 0;
  double z_shift_ = 0;  // lift/lower: stage-frame height = z - z_shift_ [m] (scale 1)
  double z_entry_ = 0;  // height at the stage's entry [m]
  double z_scale_ = 1;  // lowering onto a goal's height: stage height = stageZ(z) (enter()) [-]
  double stageZ(double z) const { return z_entry_ - z_shift_ + z_scale_ * (z - z_entry_); }
  Eigen::Vector2d xy_shift_ = Eigen::Vector2d::Zero();  // carry: stage-frame position = (x, y) - xy_shift_ [m]
  Eigen::VectorXd in1_, out1_, in2_, out2_;
  Eigen::MatrixXd cov2_;
  // Following and monitoring.
  std::optional<PhaseEstimator> phase_;
  std::optional<learning::TaskAnomalyScorer> scorer_;
  std::optional<PartnerMonitor> monitor_;
  int last_event_ = kEventNone;
  double resume_ = 1.0;                             // 0 .. 1: progress of the resume ramp since the last event cleared
  double stop_from_ = 1.0;                          // feed-forward scale when the current stop began [-]
  double z0_ = 0;                                   // flange height when the reproduction started [m]
  Eigen::Vector3d hold_ = Eigen::Vector3d::Zero();  // reaction's held / returned-to position [m]
  void react(const PolicyInput& in, PolicyOutput& out);
  // Pivot encoder: filtered axis, and (grasp, far end) positions over the last encoder_window_s (ring).
  /// The pivot encoder's rules: `carry_phase` (the carry's progress, < 0 outside it) / `mid_vertical` (-1 mid-lowering,
  /// +1 mid-lift, 0 elsewhere) arm the stop rules (across the object in the carry, vertical in the lowering and the
  /// lift); the release rule (the far end falling) acts in every stage.
  void farEnd(const PolicyInput& in, double carry_phase, int mid_vertical, MonitorInput& mi);
  /// -1 mid-lowering, +1 mid-lift (with lift_stop_rule), else 0: the stage's progress `phase` within (0.02, 0.95).
  int midVertical(double phase) const;
  Eigen::Vector2d carry_rel0_ = Eigen::Vector2d::Zero();  // far end relative to the grasp as the carry began
  bool carry_rel0_set_ = false;
  double far_lead_ = 0;                  // the far end's lead along the carry [m] (follow_lag_ref)
  std::array<double, 256> lead_ring_{};  // its last values, one per tick (follow_lag_td's rate) [m]
  size_t lead_head_ = 0, lead_count_ = 0;
  size_t lead_win_ = 1;  // follow_lag_rate_window_s in ticks (validated: 1-250)
  Eigen::Vector3d axis_f_ = Eigen::Vector3d::UnitX();
  bool axis_init_ = false;
  std::vector<Eigen::Vector3d> far_ring_, grasp_ring_;
  size_t ring_head_ = 0, ring_count_ = 0;
  // The slow stop rule's two windows (stop_slow_window_s): far end and grasp positions, every tick.
  std::vector<Eigen::Vector3d> slow_far_, slow_grasp_;
  size_t slow_head_ = 0, slow_count_ = 0;
  bool slow_armed_ = false, slow_stop_ = false;
  double level_ref_ = 0;        // far end height over the grasp at the stage's start [m]
  int level_stage_ = -1;        // the stage level_ref_ was taken in
  bool stop_armed_ = false;     // the far end stopped abruptly and has not walked on since
  bool vertical_held_ = false;  // the lowering's (lift's) stop rule held last tick (mid_vertical)
  /// Standing for a stopped partner: whether they walked on (far end stop_walk_on_m from stand_from_).
  bool standingFor(const Eigen::Vector3d& far);
  bool stand_set_ = false;
  int walk_ticks_ = 0;                // consecutive ticks the stopped partner's end moved (stop_walk_on_s)
  bool lead_held_ = false;            // the partner leads through the swing (push_lead_force_n)
  double lead_yaw0_ = 0;              // the object's heading where that lead began [rad]
  double lead_sign_ = 0;              // +1 / -1: the lead's swing turned the object counter-clockwise / clockwise
  long lead_quiet_ticks_ = 1L << 30;  // ticks since lead_held_ last held
  bool swing_set_ = false;            // a swing began and the far end has not come back (MonitorInput::swing_returning)
  double swing_yaw0_ = 0, swing_sign_ = 0;  // the object's heading before it [rad]; +1 / -1: the way it turned
  double tilt_ = 0;          // far end's height over the grasp against the stage's level [m] (tilt_valid_)
  bool tilt_valid_ = false;  // this tick's encoder gave tilt_
  double held_level_ = 0;    // level_ref_ of the last stage before the lowering [m]
  bool held_level_set_ = false;
  bool carry_level_set_ = false;                          // held_level_ was taken in the carry (lower_level_phase)
  bool waiting_ = false;                                  // the lowering waits for the partner (lower_lead_m)
  double wait_z_ = 0;                                     // where it waits [m]
  Eigen::Vector3d stand_from_ = Eigen::Vector3d::Zero();  // where the far end stood when the robot stopped for it
  bool level_set_ = false;
  long level_settled_ticks_ = 0;  // ticks the far end has been at rest relative to the grasp (vertically)
  Eigen::Vector2d gmr_v_ = Eigen::Vector2d::Zero();  // this tick's GMR velocity before the pace and reactions [m/s]
  // TP carry: the goal, the carry's start (stage entry), the goal the current product was built for.
  bool has_goal_ = false, heading_known_ = false;
  Eigen::Vector3d goal_ = Eigen::Vector3d::Zero();
  double heading_ = 0.0;
  Eigen::Vector2d tp_start_ = Eigen::Vector2d::Zero(), tp_built_for_ = Eigen::Vector2d::Constant(1e300);
  std::optional<learning::TpCarryGmr> tp_gmr_;  // built with the policy; rebuilt in place under moved frames
  bool tp_active_ = false;                      // the carry in progress is the TP carry
};

}  // namespace cocarry
