#include "cocarry/model/mecanum.hpp"

#include <cmath>

namespace cocarry {

Mecanum::Mecanum(const WheelGeometry& w) {
  const double r = w.radius, l = w.half_length + w.half_width;
  m_ << 1, 1, 1, 1, -1, 1, 1, -1, -1 / l, 1 / l, -1 / l, 1 / l;
  m_ *= r / 4.0;
  inv_ << 1, -1, -l, 1, 1, l, 1, 1, -l, 1, -1, l;
  inv_ /= r;
}

Matrix3x4d Mecanum::G(double yaw) const {
  Eigen::Matrix3d rot = Eigen::Matrix3d::Identity();
  const double c = std::cos(yaw), s = std::sin(yaw);
  rot(0, 0) = c;
  rot(0, 1) = -s;
  rot(1, 0) = s;
  rot(1, 1) = c;
  return rot * m_;
}

}  // namespace cocarry
