#pragma once
// Automatic segmentation of a co-carrying demonstration into its lift / carry / lower motions (the paper segmented
// by hand), and manual segment files that override it.
//
// Convention: each stage is the interval of its MOTION, from the onset of the motion to where it settles; the rest
// periods between stages (the pauses) belong to no stage. (The simulator's script stage instead runs from the start
// of one motion to the start of the next; its 0->1, 1->2, 2->3 and 3->4 transitions are our lift[0], carry[0],
// lower[0] and lower[1]; our lift[1] and carry[1] are the ends of those motions, before the pause.)
//
// Method ("crossing+minjerk"), per stage, on the flange position (z for lift and lower; for the carry the
// horizontal displacement projected on the chord from the start to the end point):
//  1. rest levels: the median over the first / last rest_window_s of the demonstration (start, end) and the median
//     z between the lift's and the lower's half-way crossings (the carry height);
//  2. the transition's progress u(t) in [0, 1] between its two levels, from the smoothed signal (centred moving
//     average over smooth_window_s); its half-way crossing locates the motion;
//  3. onset and end: the samples with u in [fit_low, fit_high] around the crossing are fitted, in the least-squares
//     sense, with a minimum-jerk profile u = s((t - t0) / T), s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (linear
//     regression of t on tau = s^-1(u)); the stage is [t0, t0 + T]. Minimum jerk describes human point-to-point
//     hand motion well (Flash & Hogan 1985) and gives the onset of motions whose start is far too slow for a speed
//     threshold (a 25 s carry moves 28 um in its first 0.3 s);
//  4. fallback when the fit is poor (RMS phase residual > max_fit_residual, e.g. a motion with a long stop in the
//     middle): the stage is [last crossing of fallback_low before, first crossing of fallback_high after].
// Limitation: the onset and end are those of the best-fitting minimum-jerk profile. For a motion of another shape
// they are biased (a cosine velocity profile over 26 s: about 2 s outside the true motion, the segment containing
// it); edit segments.csv and pass it back with --segments when that matters.
// Boundaries of consecutive stages that overlap (the next motion started before the previous one settled) are both
// set to the middle of the overlap.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "cocarry/lfd/demonstration.hpp"
#include "cocarry/util/minimum_jerk.hpp"

namespace cocarry::lfd {

struct SegmentOptions {
  double smooth_window_s = 0.05;     ///< centred moving average for the crossings [s]
  double rest_window_s = 0.5;        ///< rest level = median position over this window at the start / end [s]
  double min_lift_height = 0.03;     ///< a lift / lower must change z by at least this [m]
  double min_carry_distance = 0.10;  ///< a carry must move the flange horizontally by at least this [m]
  double fit_low = 0.10;             ///< progress band used for the minimum-jerk fit [-]
  double fit_high = 0.90;
  double max_fit_residual = 0.03;  ///< RMS residual of the fitted phase tau above which the fallback is used [-]
  double fallback_low = 0.02;      ///< fallback onset / end: crossings of these progress fractions [-]
  double fallback_high = 0.98;
  int min_fit_samples = 20;  ///< fewer samples in the fit band: fallback
  void validate() const;     ///< throws InputError naming the field
};

struct Segments {
  double lift[2] = {0, 0};  ///< [start, end] in the demonstration's t [s]
  double carry[2] = {0, 0};
  double lower[2] = {0, 0};
  std::string method;  ///< "crossing+minjerk", "...fallback(lift)", "manual (file)"
};

/// Segments one demonstration. Throws InputError naming demo.source if there is no lift, carry or lower (e.g. the
/// robot never moved), or they are not in the order lift, carry, lower.
Segments segmentDemonstration(const Demonstration& demo, const SegmentOptions& options = {});

/// Checks lift_start < lift_end <= carry_start < carry_end <= lower_start < lower_end, all finite. Throws
/// InputError "<what>: ..." naming the offending pair.
void validateSegments(const Segments& s, const std::string& what);

/// The manual segment file header (also what writeSegmentsCsv writes).
inline constexpr const char* kSegmentsHeader = "source,lift_start,lift_end,carry_start,carry_end,lower_start,lower_end";

/// Reads a manual segments CSV (header kSegmentsHeader; source = log file basename; times [s] from the log's
/// first state; blank lines and lines starting with '#' ignored). Throws InputError "path:line: ..." for a missing
/// file, a wrong header, a wrong field count, a bad number, non-monotonic times or a repeated source.
std::map<std::string, Segments> loadManualSegments(const std::string& path);

/// Writes segments in the manual-segments format (so a user can edit the file and pass it back).
void writeSegmentsCsv(const std::string& path, const std::vector<std::pair<std::string, Segments>>& segments);

/// Minimum-jerk profile s(tau) (util/minimum_jerk.hpp) and its inverse on [0, 1].
using cocarry::minimumJerk;
double inverseMinimumJerk(double u);

}  // namespace cocarry::lfd
