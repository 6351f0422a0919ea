#include "cocarry/lfd/segmentation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

namespace cocarry::lfd {
namespace {

std::string num(double v, int prec = 4) {
  std::ostringstream o;
  o << std::setprecision(prec) << v;
  return o.str();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

// Centred moving average with a window of (2h+1) samples (shrinking at the ends).
std::vector<double> smooth(const std::vector<double>& x, int h) {
  const size_t n = x.size();
  std::vector<double> prefix(n + 1, 0.0), out(n);
  for (size_t i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  for (size_t i = 0; i < n; ++i) {
    const size_t lo = i >= static_cast<size_t>(h) ? i - static_cast<size_t>(h) : 0;
    const size_t hi = std::min(n - 1, i + static_cast<size_t>(h));
    out[i] = (prefix[hi + 1] - prefix[lo]) / static_cast<double>(hi - lo + 1);
  }
  return out;
}

struct Transition {
  double begin = 0, end = 0;
  bool fitted = false;
  double residual = 0;
};

// One monotone transition of `sig` (smoothed) from level a to level b, located by the sample i_mid where it
// crosses half-way. See the header for the method.
Transition fitTransition(const std::vector<double>& t, const std::vector<double>& sig, double a, double b, size_t i_mid,
                         const SegmentOptions& o) {
  const size_t n = t.size();
  const auto u = [&](size_t i) { return (sig[i] - a) / (b - a); };
  size_t lo = i_mid, hi = i_mid;
  while (lo > 0 && u(lo - 1) >= o.fit_low) --lo;
  while (hi + 1 < n && u(hi + 1) <= o.fit_high) ++hi;
  Transition tr;
  // Least squares t = c0 + c1 tau.
  double st = 0, stt = 0, sx = 0, sxt = 0;
  int m = 0;
  std::vector<std::pair<double, double>> pts;
  for (size_t i = lo; i <= hi; ++i) {
    const double ui = u(i);
    if (ui < o.fit_low || ui > o.fit_high) continue;
    const double tau = inverseMinimumJerk(ui);
    pts.emplace_back(tau, t[i]);
    st += tau;
    stt += tau * tau;
    sx += t[i];
    sxt += tau * t[i];
    ++m;
  }
  if (m >= o.min_fit_samples) {
    const double den = m * stt - st * st;
    if (den > 0) {
      const double c1 = (m * sxt - st * sx) / den;
      const double c0 = (sx - c1 * st) / m;
      if (c1 > 0) {
        double r2 = 0;
        for (const auto& [tau, ti] : pts) r2 += std::pow(tau - (ti - c0) / c1, 2);
        tr.residual = std::sqrt(r2 / m);
        if (tr.residual <= o.max_fit_residual) {
          tr.begin = c0;
          tr.end = c0 + c1;
          tr.fitted = true;
        }
      }
    }
  }
  if (!tr.fitted) {
    size_t i0 = i_mid, i1 = i_mid;
    while (i0 > 0 && u(i0 - 1) >= o.fallback_low) --i0;
    while (i1 + 1 < n && u(i1 + 1) <= o.fallback_high) ++i1;
    tr.begin = t[i0 > 0 ? i0 - 1 : 0];
    tr.end = t[std::min(n - 1, i1 + 1)];
  }
  tr.begin = std::max(tr.begin, t.front());
  tr.end = std::min(tr.end, t.back());
  return tr;
}

void resolveOverlap(double& end_prev, double& start_next) {
  if (end_prev > start_next) end_prev = start_next = 0.5 * (end_prev + start_next);
}

}  // namespace

double inverseMinimumJerk(double u) {
  if (u <= 0) return 0;
  if (u >= 1) return 1;
  double lo = 0, hi = 1;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (minimumJerk(mid) < u ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

void SegmentOptions::validate() const {
  const auto pos = [](double v, const char* name) {
    if (!(v > 0) || !std::isfinite(v)) throw InputError(std::string("segmentation: ") + name + " must be > 0");
  };
  pos(smooth_window_s, "smooth_window_s");
  pos(rest_window_s, "rest_window_s");
  pos(min_lift_height, "min_lift_height");
  pos(min_carry_distance, "min_carry_distance");
  pos(max_fit_residual, "max_fit_residual");
  if (!(0 < fit_low && fit_low < 0.5 && 0.5 < fit_high && fit_high < 1))
    throw InputError("segmentation: need 0 < fit_low < 0.5 < fit_high < 1");
  if (!(0 < fallback_low && fallback_low < 0.5 && 0.5 < fallback_high && fallback_high < 1))
    throw InputError("segmentation: need 0 < fallback_low < 0.5 < fallback_high < 1");
  if (min_fit_samples < 2) throw InputError("segmentation: min_fit_samples must be >= 2");
}

Segments segmentDemonstration(const Demonstration& demo, const SegmentOptions& o) {
  o.validate();
  const std::string& src = demo.source;
  const size_t n = demo.samples.size();
  if (n < 10) throw InputError(src + ": too short to segment (" + std::to_string(n) + " samples)");
  std::vector<double> t(n), z(n), x(n), y(n);
  for (size_t i = 0; i < n; ++i) {
    t[i] = demo.samples[i].t;
    z[i] = demo.samples[i].x.z();
    x[i] = demo.samples[i].x.x();
    y[i] = demo.samples[i].x.y();
  }
  std::vector<double> dts(n - 1);
  for (size_t i = 1; i < n; ++i) dts[i - 1] = t[i] - t[i - 1];
  const double dt = std::max(median(dts), 1e-6);
  const int h = std::max(0, static_cast<int>(std::lround(0.5 * o.smooth_window_s / dt)));
  const std::vector<double> zs = smooth(z, h);

  // Rest levels at the start and the end.
  const auto window = [&](bool at_start, const std::vector<double>& v) {
    std::vector<double> w;
    for (size_t i = 0; i < n; ++i)
      if (at_start ? t[i] <= t.front() + o.rest_window_s : t[i] >= t.back() - o.rest_window_s) w.push_back(v[i]);
    return median(w);
  };
  const double z_start = window(true, z), z_end = window(false, z);
  const double z_max = *std::max_element(zs.begin(), zs.end());
  if (z_max - z_start < o.min_lift_height)
    throw InputError(src + ": no lift found: the flange rises by at most " + num(z_max - z_start) +
                     " m (min_lift_height " + num(o.min_lift_height) + " m)" +
                     (z_max - z_start < 1e-3 ? "; the robot does not move vertically" : ""));
  if (z_max - z_end < o.min_lift_height)
    throw InputError(src + ": no lower found: the flange ends only " + num(z_max - z_end) +
                     " m below its highest point (min_lift_height " + num(o.min_lift_height) + " m)");
  // Half-way crossings with the maximum as a provisional top, then the carry height as the median in between.
  size_t il = 0;
  while (il < n && zs[il] < z_start + 0.5 * (z_max - z_start)) ++il;
  size_t iw = n - 1;
  while (iw > 0 && zs[iw] < z_end + 0.5 * (z_max - z_end)) --iw;
  if (!(il < iw)) throw InputError(src + ": the flange goes down before it goes up: no lift then lower found");
  const double z_top = median(std::vector<double>(z.begin() + static_cast<std::ptrdiff_t>(il),
                                                  z.begin() + static_cast<std::ptrdiff_t>(iw) + 1));
  il = 0;
  while (il < n && zs[il] < 0.5 * (z_start + z_top)) ++il;
  iw = n - 1;
  while (iw > 0 && zs[iw] < 0.5 * (z_end + z_top)) --iw;
  if (il >= n || iw == 0 || !(il < iw))
    throw InputError(src + ": could not locate the lift and the lower (carry height " + num(z_top) + " m)");

  // Carry: progress along the chord from the start to the end point.
  const Eigen::Vector2d p0(window(true, x), window(true, y)), p1(window(false, x), window(false, y));
  const double dist = (p1 - p0).norm();
  if (dist < o.min_carry_distance)
    throw InputError(src + ": no carry found: the flange ends " + num(dist) +
                     " m from where it started (min_carry_distance " + num(o.min_carry_distance) + " m)");
  const Eigen::Vector2d e = (p1 - p0) / dist;
  std::vector<double> p(n);
  for (size_t i = 0; i < n; ++i) p[i] = (Eigen::Vector2d(x[i], y[i]) - p0).dot(e);
  const std::vector<double> ps = smooth(p, h);
  size_t ic = 0;
  while (ic < n && ps[ic] < 0.5 * dist) ++ic;
  if (ic >= n) throw InputError(src + ": no carry found");
  if (!(il < ic && ic < iw))
    throw InputError(src + ": the stages are not in the order lift, carry, lower (half-way points at t = " +
                     num(t[il]) + ", " + num(t[ic]) + ", " + num(t[iw]) + " s)");

  const Transition lift = fitTransition(t, zs, z_start, z_top, il, o);
  const Transition carry = fitTransition(t, ps, 0.0, dist, ic, o);
  // The lower: progress from the carry height down to the end level; iw is the last sample above half-way.
  const Transition lower = fitTransition(t, zs, z_top, z_end, std::min(iw + 1, n - 1), o);

  Segments s;
  s.lift[0] = lift.begin;
  s.lift[1] = lift.end;
  s.carry[0] = carry.begin;
  s.carry[1] = carry.end;
  s.lower[0] = lower.begin;
  s.lower[1] = lower.end;
  resolveOverlap(s.lift[1], s.carry[0]);
  resolveOverlap(s.carry[1], s.lower[0]);
  s.method = "crossing+minjerk";
  std::string fb;
  if (!lift.fitted) fb += std::string(fb.empty() ? "" : ",") + "lift";
  if (!carry.fitted) fb += std::string(fb.empty() ? "" : ",") + "carry";
  if (!lower.fitted) fb += std::string(fb.empty() ? "" : ",") + "lower";
  if (!fb.empty()) s.method += " fallback(" + fb + ")";
  validateSegments(s, src);
  return s;
}

void validateSegments(const Segments& s, const std::string& what) {
  const double v[6] = {s.lift[0], s.lift[1], s.carry[0], s.carry[1], s.lower[0], s.lower[1]};
  static const char* names[6] = {"lift_start", "lift_end", "carry_start", "carry_end", "lower_start", "lower_end"};
  for (int i = 0; i < 6; ++i)
    if (!std::isfinite(v[i])) throw InputError(what + ": " + names[i] + " is not a finite number");
  for (int i = 0; i < 5; ++i) {
    const bool strict = i % 2 == 0;  // start < end within a stage, end <= start between stages
    if (strict ? !(v[i] < v[i + 1]) : !(v[i] <= v[i + 1]))
      throw InputError(what + ": " + names[i] + " (" + num(v[i], 6) + ") must be " + (strict ? "<" : "<=") + " " +
                       names[i + 1] + " (" + num(v[i + 1], 6) + ")");
  }
}

std::map<std::string, Segments> loadManualSegments(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the segments file");
  std::map<std::string, Segments> out;
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string tl = trim(line);
    if (tl.empty() || tl[0] == '#') continue;
    const std::string where = path + ":" + std::to_string(lineno);
    std::vector<std::string> f = splitString(tl, ',');
    for (auto& s : f) s = trim(s);
    if (!header) {
      std::string joined;
      for (size_t i = 0; i < f.size(); ++i) joined += (i ? "," : "") + f[i];
      if (joined != kSegmentsHeader)
        throw InputError(where + ": expected the header '" + std::string(kSegmentsHeader) + "', got '" + tl + "'");
      header = true;
      continue;
    }
    if (f.size() != 7)
      throw InputError(where + ": expected 7 fields (source and 6 times), got " + std::to_string(f.size()));
    if (f[0].empty()) throw InputError(where + ": empty source");
    static const char* names[6] = {"lift_start", "lift_end", "carry_start", "carry_end", "lower_start", "lower_end"};
    double v[6];
    for (int i = 0; i < 6; ++i) v[i] = parseDouble(f[static_cast<size_t>(i) + 1], where + ": " + names[i]);
    Segments s;
    s.lift[0] = v[0];
    s.lift[1] = v[1];
    s.carry[0] = v[2];
    s.carry[1] = v[3];
    s.lower[0] = v[4];
    s.lower[1] = v[5];
    s.method = "manual (" + path + ")";
    validateSegments(s, where + " (" + f[0] + ")");
    if (!out.emplace(f[0], s).second) throw InputError(where + ": source '" + f[0] + "' appears twice");
  }
  if (!header)
    throw InputError(path + ": empty segments file (expected the header '" + std::string(kSegmentsHeader) + "')");
  return out;
}

void writeSegmentsCsv(const std::string& path, const std::vector<std::pair<std::string, Segments>>& segments) {
  std::ofstream out(path);
  if (!out) throw InputError(path + ": cannot write the segments file");
  out << kSegmentsHeader << "\n" << std::fixed << std::setprecision(4);
  for (const auto& [src, s] : segments) {
    if (src.find(',') != std::string::npos) throw InputError(path + ": source name '" + src + "' contains a comma");
    out << src << "," << s.lift[0] << "," << s.lift[1] << "," << s.carry[0] << "," << s.carry[1] << "," << s.lower[0]
        << "," << s.lower[1] << "\n";
  }
  if (!out) throw InputError(path + ": write failed");
}

}  // namespace cocarry::lfd
