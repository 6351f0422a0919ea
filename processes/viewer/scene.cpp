#include "cocarry/processes/viewer/scene.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace cocarry::viewer {

using nlohmann::json;

namespace {
json vec(const Eigen::Vector3d& v) {
  return {{"x", v.x()}, {"y", v.y()}, {"z", v.z()}};
}
json quat(const Eigen::Quaterniond& q) {
  return {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}};
}
json pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  return {{"position", vec(p)}, {"orientation", quat(q)}};
}
json color(double r, double g, double b, double a = 1.0) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}
bool has3(const json& j, const char* k) {
  return j.is_object() && j.contains(k) && j[k].is_array() && j[k].size() >= 3;
}
Eigen::Vector3d v3(const json& a, size_t off = 0) {
  return {a[off].get<double>(), a[off + 1].get<double>(), a[off + 2].get<double>()};
}

json entity(const std::string& id, int64_t t) {
  return {{"timestamp", fgTime(t)},     {"frame_id", "world"},    {"id", id},
          {"lifetime", fgTime(0)},      {"frame_locked", false},  {"metadata", json::array()},
          {"arrows", json::array()},    {"cubes", json::array()}, {"spheres", json::array()},
          {"cylinders", json::array()}, {"lines", json::array()}, {"triangles", json::array()},
          {"texts", json::array()},     {"models", json::array()}};
}
}  // namespace

json fgTime(int64_t us) {
  const int64_t sec = us >= 0 ? us / 1000000 : -((-us + 999999) / 1000000);
  return {{"sec", sec}, {"nsec", (us - sec * 1000000) * 1000}};
}

json frameTransformJson(const LinkTransform& t, int64_t utime_us) {
  const Eigen::Quaterniond q(t.parent_to_child.rotation());
  return {{"timestamp", fgTime(utime_us)},
          {"parent_frame_id", t.parent},
          {"child_frame_id", t.child},
          {"translation", vec(t.parent_to_child.translation())},
          {"rotation", quat(q)}};
}

Eigen::Quaterniond xTo(const Eigen::Vector3d& d) {
  if (d.norm() < 1e-12) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), d.normalized());
}

std::vector<Eigen::Vector3d> ellipse(const Eigen::Vector2d& mean, const Eigen::Matrix2d& cov, double sigma, double z,
                                     int n) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(0.5 * (cov + cov.transpose()));
  const Eigen::Vector2d ev = es.eigenvalues().cwiseMax(0.0).cwiseSqrt() * sigma;
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    const Eigen::Vector2d p = mean + es.eigenvectors() * Eigen::Vector2d(ev[0] * std::cos(a), ev[1] * std::sin(a));
    pts.emplace_back(p.x(), p.y(), z);
  }
  return pts;
}

void SceneBuilder::addPathPoint(int64_t seq, const Eigen::Vector3d& f) {
  if (paths_.empty() || seq < last_seq_) {
    paths_.emplace_back();
    while (paths_.size() > opt_.max_paths) paths_.pop_front();
  }
  last_seq_ = seq;
  auto& p = paths_.back();
  if (p.empty() || (p.back() - f).norm() >= opt_.path_min_step_m) {
    if (p.size() >= opt_.path_max_points) p.erase(p.begin());
    p.push_back(f);
  }
}

json SceneBuilder::sceneUpdate(const SceneInputs& in, int64_t t) const {
  json ents = json::array();
  const double s = opt_.force_scale_m_per_n;
  auto arrow = [&](const Eigen::Vector3d& at, const Eigen::Vector3d& f, json c) {
    const double len = f.norm() * s;
    return json{{"pose", pose(at, xTo(f))}, {"shaft_length", 0.8 * len}, {"shaft_diameter", 0.015},
                {"head_length", 0.2 * len}, {"head_diameter", 0.04},     {"color", std::move(c)}};
  };
  std::optional<Eigen::Vector3d> flange;
  if (has3(in.state, "ee_pose_task")) flange = v3(in.state["ee_pose_task"]);

  // The object and the partner at its far end (ground truth: the simulation's).
  if (in.ground_truth.is_object() && in.ground_truth.contains("object_pose")) {
    const json& op = in.ground_truth["object_pose"];
    const Eigen::Vector3d p = v3(op);
    const Eigen::Quaterniond q(op[3].get<double>(), op[4].get<double>(), op[5].get<double>(), op[6].get<double>());
    json e = entity("object", t);
    e["cubes"].push_back(
        {{"pose", pose(p, q.normalized())}, {"size", vec(opt_.object_size)}, {"color", color(0.8, 0.55, 0.25, 0.9)}});
    ents.push_back(e);
    // The partner holds the far end: its hand there, a figure standing on the floor below it.
    const Eigen::Vector3d hand = p + q.normalized() * Eigen::Vector3d(0.5 * opt_.object_size.x(), 0, 0);
    Eigen::Vector3d away = q.normalized() * Eigen::Vector3d::UnitX();
    away.z() = 0;
    away = away.norm() > 1e-9 ? away.normalized() : Eigen::Vector3d::UnitX();
    const Eigen::Vector3d feet(hand.x() + 0.35 * away.x(), hand.y() + 0.35 * away.y(), opt_.floor_z);
    const double h = opt_.partner_height;
    json pe = entity("partner", t);
    pe["cylinders"].push_back({{"pose", pose(feet + Eigen::Vector3d(0, 0, 0.4 * h))},
                               {"size", vec({0.3, 0.3, 0.8 * h})},
                               {"bottom_scale", 1.0},
                               {"top_scale", 1.0},
                               {"color", color(0.3, 0.5, 0.8, 0.9)}});
    pe["spheres"].push_back({{"pose", pose(feet + Eigen::Vector3d(0, 0, 0.9 * h))},
                             {"size", vec({0.22, 0.22, 0.22})},
                             {"color", color(0.95, 0.8, 0.65, 1.0)}});
    pe["lines"].push_back({{"type", 0},
                           {"pose", pose(Eigen::Vector3d::Zero())},
                           {"thickness", 0.04},
                           {"scale_invariant", false},
                           {"points", json::array({vec(feet + Eigen::Vector3d(0, 0, 0.72 * h)), vec(hand)})},
                           {"color", color(0.3, 0.5, 0.8, 1.0)},
                           {"colors", json::array()},
                           {"indices", json::array()}});
    if (has3(in.ground_truth, "user_force")) {
      const Eigen::Vector3d uf = v3(in.ground_truth["user_force"]);
      if (uf.norm() > 1e-6) pe["arrows"].push_back(arrow(hand, uf, color(0.2, 0.4, 1.0)));
    }
    ents.push_back(pe);
  }
  // Forces at the flange: the estimated external wrench, the learned support force (vertical, on the object).
  json fe = entity("forces", t);
  if (flange && in.wrench.is_object() && has3(in.wrench, "force")) {
    const Eigen::Vector3d f = v3(in.wrench["force"]);
    if (f.norm() > 1e-6) fe["arrows"].push_back(arrow(*flange, f, color(1.0, 0.2, 0.2)));
  }
  if (flange && in.task_status.is_object() && in.task_status.contains("support_force")) {
    const double fs = in.task_status["support_force"].get<double>();
    if (std::abs(fs) > 1e-6)
      fe["arrows"].push_back(
          arrow(*flange + Eigen::Vector3d(0, 0.05, 0), Eigen::Vector3d(0, 0, fs), color(0.1, 0.8, 0.3)));
  }
  ents.push_back(fe);
  // The carry model's components in the floor plane (its x and y dimensions by name), ellipses at sigma.
  json ge = entity("gmm", t);
  for (const auto& m : in.models) {
    if (!m.is_object() || m.value("stage", 0) != 2) continue;
    const auto& names = m["dim_names"];
    int ix = -1, iy = -1;
    for (size_t i = 0; i < names.size(); ++i) {
      if (names[i] == "x") ix = static_cast<int>(i);
      if (names[i] == "y") iy = static_cast<int>(i);
    }
    if (ix < 0 || iy < 0) continue;
    const int dim = m["dim"];
    for (size_t k = 0; k < m["means"].size(); ++k) {
      const auto& mu = m["means"][k];
      const auto& c = m["covariances"][k];
      Eigen::Matrix2d cov;
      cov << c[ix * dim + ix].get<double>(), c[ix * dim + iy].get<double>(), c[iy * dim + ix].get<double>(),
          c[iy * dim + iy].get<double>();
      json pts = json::array();
      for (const auto& p :
           ellipse({mu[ix].get<double>(), mu[iy].get<double>()}, cov, opt_.ellipse_sigma, opt_.floor_z + 0.002))
        pts.push_back(vec(p));
      ge["lines"].push_back({{"type", 1},
                             {"pose", pose(Eigen::Vector3d::Zero())},
                             {"thickness", 0.01},
                             {"scale_invariant", false},
                             {"points", pts},
                             {"color", color(0.7, 0.3, 0.9, 0.9)},
                             {"colors", json::array()},
                             {"indices", json::array()}});
    }
    if (has3(m, "target")) {
      // The learned carry goal, on the floor.
      Eigen::Vector3d g = v3(m["target"]);
      g.z() = opt_.floor_z;
      ge["cylinders"].push_back({{"pose", pose(g + Eigen::Vector3d(0, 0, 0.005))},
                                 {"size", vec({0.12, 0.12, 0.01})},
                                 {"bottom_scale", 1.0},
                                 {"top_scale", 1.0},
                                 {"color", color(0.7, 0.3, 0.9, 0.6)}});
    }
  }
  ents.push_back(ge);
  // Paths of the flange over the plant runs seen (demonstrations and reproductions), on the floor.
  json pa = entity("paths", t);
  for (size_t i = 0; i < paths_.size(); ++i) {
    if (paths_[i].size() < 2) continue;
    json pts = json::array();
    for (const auto& p : paths_[i]) pts.push_back(vec({p.x(), p.y(), opt_.floor_z + 0.001}));
    const double a = 0.3 + 0.7 * static_cast<double>(i + 1) / static_cast<double>(paths_.size());
    pa["lines"].push_back({{"type", 0},
                           {"pose", pose(Eigen::Vector3d::Zero())},
                           {"thickness", 0.008},
                           {"scale_invariant", false},
                           {"points", pts},
                           {"color", color(0.2, 0.2, 0.2, a)},
                           {"colors", json::array()},
                           {"indices", json::array()}});
  }
  ents.push_back(pa);
  // The goal: a GOAL message's position or target where that channel exists, else the current stage's target.
  json go = entity("goal", t);
  std::optional<Eigen::Vector3d> goal;
  for (const char* k : {"position", "target", "goal"})
    if (!goal && has3(in.goal, k)) goal = v3(in.goal[k]);
  if (!goal && in.task_status.is_object() && has3(in.task_status, "stage_target") &&
      in.task_status.value("stage", 0) > 0 && in.task_status.value("stage", 0) < 4)
    goal = v3(in.task_status["stage_target"]);
  if (goal) {
    go["spheres"].push_back(
        {{"pose", pose(*goal)}, {"size", vec({0.05, 0.05, 0.05})}, {"color", color(1.0, 0.85, 0.0, 0.9)}});
    go["lines"].push_back({{"type", 0},
                           {"pose", pose(Eigen::Vector3d::Zero())},
                           {"thickness", 0.005},
                           {"scale_invariant", false},
                           {"points", json::array({vec(*goal), vec({goal->x(), goal->y(), opt_.floor_z})})},
                           {"color", color(1.0, 0.85, 0.0, 0.9)},
                           {"colors", json::array()},
                           {"indices", json::array()}});
  }
  ents.push_back(go);
  return {{"deletions", json::array()}, {"entities", ents}};
}

}  // namespace cocarry::viewer
