#pragma once
// The derived channels' messages, as Foxglove well-known schemas in JSON: foxglove.FrameTransform per URDF link and
// one foxglove.SceneUpdate with the object, the partner, the force arrows, the carry model's ellipses in the floor
// plane, the paths walked so far and the goal marker. Built from the latest messages as JSON (the generated
// toJson), so it needs no bus and is unit-tested on hand-made messages.
#include <Eigen/Geometry>
#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cocarry/processes/viewer/robot_frames.hpp"

namespace cocarry::viewer {

struct SceneOptions {
  Eigen::Vector3d object_size{0.6, 0.1, 0.05};  // object box [m] (scenario object.length, width, height)
  double floor_z = -0.35;                       // floor height in the task frame [m] (the URDF: 0.35 m below)
  double force_scale_m_per_n = 0.02;            // arrow length per newton [m/N]
  double partner_height = 1.7;                  // partner figure's height [m]
  double ellipse_sigma = 2.0;                   // GMM ellipses drawn at this many standard deviations [-]
  double path_min_step_m = 0.01;                // a path point is kept when the flange moved this far [m]
  size_t path_max_points = 5000;                // per path
  size_t max_paths = 16;                        // paths kept (one per plant run; the oldest dropped)
};

/// {sec, nsec} of a time in microseconds.
nlohmann::json fgTime(int64_t utime_us);
nlohmann::json frameTransformJson(const LinkTransform& t, int64_t utime_us);

/// The latest messages the scene is drawn from (JSON of the lcm types; null: none yet).
struct SceneInputs {
  nlohmann::json state, ground_truth, wrench, task_status, goal;
  std::vector<nlohmann::json> models;  // latest GMM_MODEL per stage
};

class SceneBuilder {
 public:
  explicit SceneBuilder(SceneOptions opt = {}) : opt_(opt) {}
  /// Feeds a state to the paths (a new plant run, seen as a lower seq, starts a new path).
  void addPathPoint(int64_t seq, const Eigen::Vector3d& flange);
  nlohmann::json sceneUpdate(const SceneInputs& in, int64_t utime_us) const;
  const std::deque<std::vector<Eigen::Vector3d>>& paths() const { return paths_; }
  void clearPaths() { paths_.clear(), last_seq_ = -1; }

 private:
  SceneOptions opt_;
  std::deque<std::vector<Eigen::Vector3d>> paths_;
  int64_t last_seq_ = -1;
};

/// Quaternion turning +x onto direction d (Foxglove arrows point along their pose's +x); identity for d = 0.
Eigen::Quaterniond xTo(const Eigen::Vector3d& d);
/// Points of the ellipse of 2x2 covariance `cov` about `mean` at `sigma` standard deviations, at height z.
std::vector<Eigen::Vector3d> ellipse(const Eigen::Vector2d& mean, const Eigen::Matrix2d& cov, double sigma, double z,
                                     int n = 48);

}  // namespace cocarry::viewer
