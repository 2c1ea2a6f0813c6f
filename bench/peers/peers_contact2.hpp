// Pinocchio's braced forward dynamics with two contact points (the two-forearm Talos row of
// bench/peers/run.sh): each point on the plane normal to a world axis through its position, one
// normal row each, the same KKT solve as peers_contact.cpp. Kept out of peers.hpp so that the
// other Pinocchio translation units do not rebuild for it.
#pragma once

#include "peers.hpp"

struct Braced2 {
  Pinocchio &p;
  pin::FrameIndex frame[2] = {0, 0};
  int axis[2] = {2, 2};
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6;
  Eigen::Matrix<double, 2, Eigen::Dynamic> J;
  Eigen::Vector2d gamma;

  // Adds an operational frame at each point (on the named link's body frame) and rebuilds p.data.
  Braced2(Pinocchio &p, const std::string link[2], const Eigen::Vector3d point[2], const int axis[2]);
  // plane[c]: the plane's coordinate along axis[c]. The multipliers are p.data.lambda_c[0..2].
  const VectorXd &solve(const State &s, const double plane[2]);
};
