// Pinocchio's braced forward dynamics with two contacts (see peers_contact2.hpp).

#include "peers_contact2.hpp"

#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/contact-dynamics.hpp>
#include <pinocchio/algorithm/frames.hpp>

Braced2::Braced2(Pinocchio &pin_, const std::string link[2], const Eigen::Vector3d point[2], const int axis_[2]) : p(pin_) {
  for (int c = 0; c < 2; ++c) {
    if (!p.model.existBodyName(link[c])) fail(p.r.name + ": Pinocchio has no body " + link[c]);
    pin::FrameIndex body = p.model.getFrameId(link[c], pin::BODY);
    const pin::Frame &bf = p.model.frames[body];
    pin::SE3 placement = bf.placement * pin::SE3(Eigen::Matrix3d::Identity(), point[c]);
    frame[c] = p.model.addFrame(pin::Frame("peer_contact2_" + std::to_string(c), bf.parentJoint, body, placement, pin::OP_FRAME));
    axis[c] = axis_[c];
  }
  p.data = pin::Data(p.model);
  J6 = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, p.r.nv);
  J = Eigen::Matrix<double, 2, Eigen::Dynamic>::Zero(2, p.r.nv);
}

const VectorXd &Braced2::solve(const State &s, const double plane[2]) {
  const Robot &r = p.r;
  pin::computeAllTerms(p.model, p.data, s.q, s.v);
  const double w = r.baumgarte;
  for (int c = 0; c < 2; ++c) {
    J6.setZero();
    pin::getFrameJacobian(p.model, p.data, frame[c], pin::LOCAL_WORLD_ALIGNED, J6);  // also sets oMf[frame]
    J.row(c) = J6.row(axis[c]);
    const double acc = pin::getFrameClassicalAcceleration(p.model, p.data, frame[c], pin::LOCAL_WORLD_ALIGNED).linear()[axis[c]];
    const double vel = pin::getFrameVelocity(p.model, p.data, frame[c], pin::LOCAL_WORLD_ALIGNED).linear()[axis[c]];
    const double gap = p.data.oMf[frame[c]].translation()[axis[c]] - plane[c];
    // Pinocchio's convention: J qdd + gamma = 0.
    gamma(c) = acc + 2.0 * w * vel + w * w * gap;
  }
  p.tau_eff.noalias() = s.tau_c - r.damping.cwiseProduct(s.v);
  return pin::forwardDynamics(p.model, p.data, p.tau_eff, J, gamma, 0.0);
}
