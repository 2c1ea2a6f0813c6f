// Shared declarations of the peers benchmark (bench/peers/run.sh). Pinocchio's side is split over
// several translation units (peers_model.cpp, peers_rnea.cpp, peers_crba.cpp, peers_aba.cpp,
// peers_contact.cpp) only so that the build runs in parallel; all are compiled with the same flags.
#pragma once

#include <pinocchio/multibody.hpp>

#include <string>
#include <vector>

namespace pin = pinocchio;
using Eigen::MatrixXd;
using Eigen::VectorXd;

[[noreturn]] void fail(const std::string &what);

struct State {
  VectorXd q, v, a, tau, tau_c;
  double plane;  // the plane's coordinate along the contact axis
};

struct Robot {
  std::string name, urdf, link;
  int nv = 0, axis = 1;
  // brace's joints in brace's order; Pinocchio numbers a tree's joints its own way. The input's
  // vectors (J_m, damping, the states) come in brace's order and the Pinocchio constructor
  // permutes them into Pinocchio's: perm[k] is the velocity index of brace's joint k.
  std::vector<std::string> joints;
  std::vector<int> perm;
  // Joints locked at a value (Panda's fingers): Pinocchio's buildReducedModel, brace's sidecar.
  std::vector<std::pair<std::string, double>> locked;
  bool mujoco = true;  // MuJoCo cannot load URDFs whose meshes are missing (example-robot-data)
  double gravity[3] = {0, 0, 0}, baumgarte = 0, rk4_step = 0.01;
  Eigen::Vector3d point;
  VectorXd armature, damping;
  std::vector<State> states;
};

// Pinocchio on one robot: the model read from the URDF with brace's gravity, J_m as
// model.armature, and an operational frame at the contact point.
struct Pinocchio {
  pin::Model model;
  pin::Data data;
  pin::FrameIndex frame = 0;
  const Robot &r;
  // Preallocated work vectors.
  VectorXd tau_eff, zero;
  Eigen::Matrix<double, 6, Eigen::Dynamic> J6;
  Eigen::Matrix<double, 1, Eigen::Dynamic> Jrow;
  Eigen::Matrix<double, 1, 1> gamma;

  // peers_model.cpp. Fills robot.perm and permutes robot's vectors into Pinocchio's order.
  explicit Pinocchio(Robot &robot);

  // peers_rnea.cpp, peers_crba.cpp, peers_aba.cpp
  // RNEA with the motors: M qdd + h + g + J_m qdd (model.armature) + (D + D_m) qd.
  const VectorXd &rnea(const State &s);
  // M + J_m (upper triangle; Pinocchio adds the armature).
  const MatrixXd &crba(const State &s);
  // (M + J_m) qdd = tau - h - g - (D + D_m) qd.
  const VectorXd &aba(const State &s);
  // h + g.
  const VectorXd &nle(const State &s);

  // peers_contact.cpp
  // The braced forward dynamics: computeAllTerms (M + J_m, nle, joint Jacobians), the contact
  // point's normal Jacobian row, its bias n.(Jdot qd) with Baumgarte's terms as brace's
  // (C-ddot + 2 w C-dot + w^2 C = 0), and the KKT solve of contact-dynamics.hpp. The multiplier
  // (f_n) is data.lambda_c[0].
  const VectorXd &constrained(const State &s);
  // The same with the bias taken after an explicit forwardKinematics(q, v, 0) (computeAllTerms
  // already leaves that acceleration in data.a).
  const VectorXd &constrained_fk(const State &s);
  // The literal recipe: as constrained_fk, the last step as forwardDynamics(q, v, ...),
  // which runs computeAllTerms once more.
  const VectorXd &constrained_literal(const State &s);
  // The bias acceleration along the contact axis, after computeAllTerms, optionally followed by
  // forwardKinematics(q, v, 0).
  double bias_acceleration(const State &s, bool fk);
};
