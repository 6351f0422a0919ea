#include "cocarry/lfd/tp_training.hpp"

#include <cmath>
#include <string>

#include "cocarry/lfd/training.hpp"
#include "cocarry/util/error.hpp"

namespace cocarry::lfd {

void TpCarryOptions::validate() const {
  if (k < 1 || k > 16) throw InputError("TP carry: k " + std::to_string(k) + " must be in [1, 16] (TPGMM_MODEL)");
  if (!(sample_rate_hz > 0) || !std::isfinite(sample_rate_hz))
    throw InputError("TP carry: sample_rate_hz must be positive");
}

std::vector<learning::TpFrame> carryFrames(const Eigen::MatrixXd& d) {
  if (d.rows() < 2 || d.cols() != 4) throw InputError("TP carry: a carry segment needs >= 2 samples of x, y, dx, dy");
  const Eigen::Vector2d s = d.row(0).head<2>().transpose();
  const Eigen::Vector2d g = d.row(d.rows() - 1).head<2>().transpose();
  const Eigen::Vector2d a = g - s;
  if (a.norm() < 1e-3) throw InputError("TP carry: a carry segment that does not move (start = goal)");
  return {learning::planarPoseFrame(s, 0.0), learning::planarPoseFrame(g, std::atan2(a.y(), a.x()))};
}

learning::TpGmmModel trainTpCarry(const std::vector<Demonstration>& demos, const std::vector<Segments>& segments,
                                  const TpCarryOptions& o) {
  o.validate();
  if (demos.size() != segments.size()) throw InputError("TP carry: demonstrations and segments differ in number");
  if (demos.size() < 2) throw InputError("TP carry: needs >= 2 demonstrations (to different goals)");
  std::vector<learning::TpDemo> tp;
  Eigen::Index n = 0;
  for (size_t i = 0; i < demos.size(); ++i) {
    learning::TpDemo d;
    d.data = stageData({demos[i]}, {segments[i]}, learning::kStageCarry, o.sample_rate_hz);
    try {
      d.frames = carryFrames(d.data);
    } catch (const InputError& e) {
      throw InputError(demos[i].source + ": " + e.what());
    }
    n += d.data.rows();
    tp.push_back(std::move(d));
  }
  if (n < 5 * o.k)
    throw InputError("TP carry: " + std::to_string(n) + " samples for K = " + std::to_string(o.k) + " (need >= 5 K)");
  learning::TpGmmFitOptions fo = o.fit;
  fo.gmm.num_components = o.k;
  fo.gmm.seed = o.seed;
  learning::TpGmmFitResult r = learning::fitTpGmm(tp, fo, {"x", "y", "dx", "dy"}, {"m", "m", "m/s", "m/s"});
  learning::TpGmmModel& m = r.model;
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  m.stage = learning::kStageCarry;
  m.version = o.version;
  m.num_demonstrations = static_cast<int>(demos.size());
  m.validate();
  return m;
}

}  // namespace cocarry::lfd
