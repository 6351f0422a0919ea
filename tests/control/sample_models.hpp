#pragma once
// Small valid stage models (two-component impedance along z, one-component carry along x) for the reproduction
// policy and the controller node tests.
#include "cocarry/learning/gmm.hpp"

namespace cocarry::test {

/// Two components along z with their mean forces: a biased impedance model of a vertical stage.
inline learning::GmmModel impedanceModel(int stage, double z0, double z1, double f, int64_t version = 0) {
  learning::GmmModel m;
  m.dim_names = {"z", "dz", "f_z"};
  m.dim_units = {"m", "m/s", "N"};
  m.priors = Eigen::Vector2d(0.5, 0.5);
  m.means = {Eigen::Vector3d(z0, 0.0, f), Eigen::Vector3d(z1, 0.0, f)};
  m.covariances = {Eigen::Vector3d(1e-3, 1e-3, 1).asDiagonal(), Eigen::Vector3d(1e-3, 1e-3, 1).asDiagonal()};
  m.norm_offset = Eigen::Vector3d::Zero();
  m.norm_scale = Eigen::Vector3d::Ones();
  m.stiffness = Eigen::Vector2d(100, 100);
  m.inputs = {0};
  m.outputs = {2};
  m.stage = stage;
  m.impedance_form = learning::kImpedanceBiased;
  m.start = Eigen::Vector3d(0.6, 0, z0);
  m.target = Eigen::Vector3d(0.6, 0, z1);
  m.duration_s = 5.0;
  m.version = version;
  return m;
}

/// One component moving along +x at 0.05 m/s.
inline learning::GmmModel carryModel(int64_t version = 0) {
  learning::GmmModel m;
  m.dim_names = {"x", "y", "dx", "dy"};
  m.dim_units = {"m", "m", "m/s", "m/s"};
  m.priors = Eigen::Matrix<double, 1, 1>(1.0);
  m.means = {Eigen::Vector4d(1.0, 0.0, 0.05, 0.0)};
  m.covariances = {Eigen::Vector4d(0.1, 0.1, 1e-4, 1e-4).asDiagonal()};
  m.norm_offset = Eigen::Vector4d::Zero();
  m.norm_scale = Eigen::Vector4d::Ones();
  m.inputs = {0, 1};
  m.outputs = {2, 3};
  m.stage = learning::kStageCarry;
  m.start = Eigen::Vector3d(0.6, 0, 0.5);
  m.target = Eigen::Vector3d(1.4, 0, 0.5);
  m.duration_s = 30.0;
  m.version = version;
  return m;
}

}  // namespace cocarry::test
