#include "cocarry/sim/inertia.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

namespace cocarry::sim {

PointMass transformed(const PointMass& body, const Eigen::Isometry3d& a_from_b) {
  PointMass out;
  out.mass = body.mass;
  out.com = a_from_b * body.com;
  out.inertia = a_from_b.linear() * body.inertia * a_from_b.linear().transpose();
  return out;
}

namespace {
// Inertia of a point mass m at offset r about the origin: m (|r|^2 I - r r^T).
Eigen::Matrix3d parallelAxis(double m, const Eigen::Vector3d& r) {
  return m * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
}
}  // namespace

PointMass combined(const PointMass& a, const PointMass& b) {
  PointMass out;
  out.mass = a.mass + b.mass;
  if (out.mass <= 0) return out;
  out.com = (a.mass * a.com + b.mass * b.com) / out.mass;
  out.inertia = a.inertia + parallelAxis(a.mass, a.com - out.com) + b.inertia + parallelAxis(b.mass, b.com - out.com);
  return out;
}

PrincipalInertia principalAxes(const Eigen::Matrix3d& inertia, const std::string& what) {
  if (!inertia.allFinite()) throw ModelError(what + ": inertia tensor is not finite");
  const double scale = std::max(inertia.cwiseAbs().maxCoeff(), 1e-300);
  if ((inertia - inertia.transpose()).cwiseAbs().maxCoeff() > 1e-9 * scale)
    throw ModelError(what + ": inertia tensor is not symmetric");
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(inertia);
  if (eig.info() != Eigen::Success) throw ModelError(what + ": inertia eigen-decomposition failed");
  PrincipalInertia p;
  p.moments = eig.eigenvalues();
  p.axes = eig.eigenvectors();
  if (p.axes.determinant() < 0) p.axes.col(2) = -p.axes.col(2);  // keep a proper rotation
  if (p.moments.minCoeff() < -1e-12 * scale) throw ModelError(what + ": inertia tensor is not positive semi-definite");
  p.moments = p.moments.cwiseMax(0.0);
  return p;
}

}  // namespace cocarry::sim
