// Pinocchio's model of one robot (see peers.hpp): the URDF reader instantiates a lot and is not
// timed, so it has a translation unit of its own.

#include "peers.hpp"

#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/model.hpp>
#include <pinocchio/parsers/urdf.hpp>

namespace {

pin::Model read_model(const Robot &r) {
  pin::Model full;
  pin::urdf::buildModel(r.urdf, full);
  if (r.locked.empty()) return full;
  std::vector<pin::JointIndex> ids;
  Eigen::VectorXd q_ref = pin::neutral(full);
  for (const auto &[name, value] : r.locked) {
    if (!full.existJointName(name)) fail(r.name + ": Pinocchio has no joint " + name + " to lock");
    pin::JointIndex id = full.getJointId(name);
    if (full.joints[id].nq() != 1) fail(r.name + ": locked joint " + name + " is not a one-coordinate joint");
    ids.push_back(id);
    q_ref[full.joints[id].idx_q()] = value;
  }
  return pin::buildReducedModel(full, ids, q_ref);
}

VectorXd to_pinocchio(const VectorXd &x, const std::vector<int> &perm) {
  VectorXd y(x.size());
  for (size_t k = 0; k < perm.size(); ++k) y[perm[k]] = x[k];
  return y;
}

}  // namespace

Pinocchio::Pinocchio(Robot &robot) : r(robot) {
  model = read_model(robot);
  if (model.nv != r.nv || model.nq != r.nv) fail(r.name + ": Pinocchio's nv (or nq) differs from brace's");
  // brace's joint k -> Pinocchio's velocity index, by name.
  if ((int)robot.joints.size() != r.nv) fail(r.name + ": expected " + std::to_string(r.nv) + " joint names");
  robot.perm.assign(r.nv, -1);
  std::vector<bool> seen(r.nv, false);
  for (int k = 0; k < r.nv; ++k) {
    const std::string &name = robot.joints[k];
    if (!model.existJointName(name)) fail(r.name + ": Pinocchio has no joint " + name);
    const auto &j = model.joints[model.getJointId(name)];
    if (j.nv() != 1 || seen[j.idx_v()]) fail(r.name + ": joint " + name + " does not map to one velocity of Pinocchio's");
    seen[j.idx_v()] = true;
    robot.perm[k] = j.idx_v();
  }
  robot.armature = to_pinocchio(robot.armature, robot.perm);
  robot.damping = to_pinocchio(robot.damping, robot.perm);
  for (State &s : robot.states) {
    s.q = to_pinocchio(s.q, robot.perm);
    s.v = to_pinocchio(s.v, robot.perm);
    s.a = to_pinocchio(s.a, robot.perm);
    s.tau = to_pinocchio(s.tau, robot.perm);
    s.tau_c = to_pinocchio(s.tau_c, robot.perm);
  }
  model.gravity.linear(Eigen::Vector3d(r.gravity[0], r.gravity[1], r.gravity[2]));
  model.armature = r.armature;
  // An operational frame at the contact point, on the link's body frame.
  if (!model.existBodyName(r.link)) fail(r.name + ": Pinocchio has no body " + r.link);
  pin::FrameIndex body = model.getFrameId(r.link, pin::BODY);
  const pin::Frame &bf = model.frames[body];
  pin::SE3 placement = bf.placement * pin::SE3(Eigen::Matrix3d::Identity(), r.point);
  frame = model.addFrame(pin::Frame("peer_contact", bf.parentJoint, body, placement, pin::OP_FRAME));
  data = pin::Data(model);
  tau_eff = VectorXd::Zero(r.nv);
  zero = VectorXd::Zero(r.nv);
  J6 = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, r.nv);
  Jrow = Eigen::Matrix<double, 1, Eigen::Dynamic>::Zero(1, r.nv);
}
