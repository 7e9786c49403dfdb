// Everything that includes pinocchio (the long translation unit of the build).
#include "state.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>
#include <pinocchio/serialization.hpp>
#include <pinocchio/spatial.hpp>

#include <stdexcept>

namespace wbc {

namespace pin = pinocchio;

struct StateImpl {
  pin::Model model;
  pin::Data data;
  std::vector<pin::FrameIndex> frame_ids;
  std::vector<std::string> frame_names;
  Eigen::VectorXd zero;
  Eigen::MatrixXd Jframe;  // getFrameJacobian's output (6 x nv)
};

RobotState::RobotState(const std::string& model_bytes) : impl_(std::make_unique<StateImpl>()) {
  auto& I = *impl_;
  boost::asio::streambuf buf;
  std::ostream os(&buf);
  os.write(model_bytes.data(), static_cast<std::streamsize>(model_bytes.size()));
  I.model.loadFromBinary(buf);
  I.data = pin::Data(I.model);
  nq = I.model.nq;
  nv = I.model.nv;
  floating_base = I.model.njoints > 1 && I.model.joints[1].shortname() == "JointModelFreeFlyer";
  q = pin::neutral(I.model);
  v = Eigen::VectorXd::Zero(nv);
  M = Eigen::MatrixXd::Zero(nv, nv);
  h = Eigen::VectorXd::Zero(nv);
  I.zero = Eigen::VectorXd::Zero(nv);
  I.Jframe = Eigen::MatrixXd::Zero(6, nv);
}

RobotState::~RobotState() = default;

int RobotState::register_frame(const std::string& name) {
  auto& I = *impl_;
  for (size_t k = 0; k < I.frame_names.size(); ++k)
    if (I.frame_names[k] == name) return static_cast<int>(k);
  if (!I.model.existFrame(name)) throw std::invalid_argument("unknown frame '" + name + "'");
  I.frame_names.push_back(name);
  I.frame_ids.push_back(I.model.getFrameId(name));
  J.push_back(Matrix6x::Zero(6, nv));
  drift.push_back(Vector6::Zero());
  velocity.push_back(Vector6::Zero());
  position.push_back(Eigen::Vector3d::Zero());
  rotation.push_back(Eigen::Matrix3d::Identity());
  return static_cast<int>(I.frame_names.size() - 1);
}

void RobotState::require_com() {
  if (com_on) return;
  com_on = true;
  mass = pin::computeTotalMass(impl_->model);
  com_jacobian = Matrix3x::Zero(3, nv);
}

void RobotState::require_centroidal() {
  require_com();
  if (centroidal_on) return;
  centroidal_on = true;
  centroidal_matrix = Matrix6x::Zero(6, nv);
}

void RobotState::update(const Eigen::Ref<const Eigen::VectorXd>& q_in, const Eigen::Ref<const Eigen::VectorXd>& v_in) {
  auto& I = *impl_;
  const auto& model = I.model;
  auto& data = I.data;
  q = q_in;
  v = v_in;
  // the quantities of wbc/state.py's calls (the Eigen::VectorXd arguments resolve to the library's explicit
  // instantiations, the ones pinocchio's Python bindings call), in one forward pass over the joints instead of
  // two: nonLinearEffects's (h, and on the way each joint's placement in its parent liMi, its velocity v and
  // its acceleration with gravity at q̈ = 0, a_gf), then what forwardKinematics(q, v, 0) would add, the
  // placements oMi and the accelerations without gravity a = a_gf + oMi⁻¹·g (a_gf's recursion is linear in its
  // root's acceleration, −g); the frames' placements updated for the registered frames only
  h = pin::nonLinearEffects(model, data, q, v);
  for (pin::JointIndex i = 1; i < static_cast<pin::JointIndex>(model.njoints); ++i) {
    const pin::JointIndex parent = model.parents[i];
    data.oMi[i] = parent > 0 ? data.oMi[parent] * data.liMi[i] : data.liMi[i];
    data.a[i] = data.a_gf[i] + data.oMi[i].actInv(model.gravity);
  }
  pin::computeJointJacobians(model, data);  // at those placements
  for (size_t k = 0; k < I.frame_ids.size(); ++k) {
    const auto fid = I.frame_ids[k];
    pin::updateFramePlacement(model, data, fid);
    const pin::Motion a = pin::getFrameAcceleration(model, data, fid, pin::LOCAL_WORLD_ALIGNED);
    const pin::Motion vf = pin::getFrameVelocity(model, data, fid, pin::LOCAL_WORLD_ALIGNED);
    drift[k].head<3>() = a.linear() + vf.angular().cross(vf.linear());  // getFrameClassicalAcceleration's
    drift[k].tail<3>() = a.angular();
    velocity[k] = vf.toVector();
    position[k] = data.oMf[fid].translation();
    rotation[k] = data.oMf[fid].rotation();
    I.Jframe.setZero();
    pin::getFrameJacobian(model, data, fid, pin::LOCAL_WORLD_ALIGNED, I.Jframe);
    J[k] = I.Jframe;
  }
  pin::crba(model, data, q, pin::Convention::LOCAL);
  M = data.M;
  M.triangularView<Eigen::StrictlyLower>() = M.transpose().triangularView<Eigen::StrictlyLower>();
  if (centroidal_on) {
    pin::computeCentroidalMapTimeVariation(model, data, q, v);
    centroidal_matrix = data.Ag;
    centroidal_momentum.noalias() = data.Ag * v;
    centroidal_drift.noalias() = data.dAg * v;
    com = data.com[0];
    com_jacobian = data.Ag.topRows<3>() / mass;
    com_velocity = centroidal_momentum.head<3>() / mass;
    com_drift = centroidal_drift.head<3>() / mass;
  } else if (com_on) {
    pin::centerOfMass(model, data, q, v, I.zero);
    com = data.com[0];
    com_velocity = data.vcom[0];
    com_drift = data.acom[0];
    com_jacobian = pin::jacobianCenterOfMass(model, data, q, false);
  }
}

void RobotState::difference(const Eigen::VectorXd& q0, const Eigen::VectorXd& q1, Eigen::VectorXd& out) const {
  pin::difference(impl_->model, q0, q1, out);
}

Eigen::Vector3d RobotState::log3(const Eigen::Matrix3d& R) { return pin::log3(R); }

}  // namespace wbc
