// FrameTask, FramePositionTask, FrameOrientationTask (tasks/frame_task.py): PD + feed-forward on a frame's
// pose, on the selected rows of the task axes R (columns in WORLD):
//
//   linear:   Rᵀ J_lin q̈ = Rᵀ (a_ref + K_d (v_ref − v) + K_p (p_ref − p) − J̇_lin v)
//   angular:  Rᵀ J_ang q̈ = Rᵀ (ω̇_ref + K_d (ω_ref − ω) + K_p log(R_ref R_fᵀ) − J̇_ang v)
//
// Params: frame, rows (selected of 0..5), axes (3 x 3), has_position, has_orientation.  Inputs per tick:
// kp, kd (6 each, 1/s², 1/s), then the references wbc/native.py evaluates: p_ref, v_ref, a_ref (3 each, m,
// m/s, m/s²) if has_position, then R_ref (9, row-major), ω_ref, ω̇_ref (3 each, rad/s, rad/s²) if
// has_orientation.
#pragma once

#include "../protocol.hpp"

namespace wbc {

class FrameTask : public Task {
 public:
  FrameTask(const Params& p, const BuildContext&)
      : frame_(p.text("frame")),
        rows_(p.ints("rows")),
        axes_(p.mat("axes", 3, 3)),
        has_position_(p.flag("has_position")),
        has_orientation_(p.flag("has_orientation")) {
    name = p.name;
    dim = static_cast<int>(rows_.size());
  }

  void bind(const Layout& layout, RobotState& state) override {
    index_ = state.register_frame(frame_);
    nv_ = layout.nv;
    col_count = layout.nv;  // rows on q̈ only
    J6_.setZero(6, layout.nv);
  }

  void fill(const RobotState& state, const Tick& tick, Rows A, VecRef b) override {
    const double* in = tick.inputs + input_offset;
    const double* position = in + 12;
    fill_rows(state, in, in + 6, position, position + 9 * has_position_, A, b);
  }

 protected:
  /// The rows for gains kp, kd (6 each) and the references: p_ref, v_ref, a_ref (9, if has_position) at
  /// ``position``, R_ref (9, row-major), ω_ref, ω̇_ref (if has_orientation) at ``orientation``.
  void fill_rows(const RobotState& state, const double* kp_in, const double* kd_in, const double* position,
                 const double* orientation, Rows A, VecRef b) {
    const int k = index_;
    const Eigen::Matrix3d RT = axes_.transpose();
    // both halves of the Jacobian in the task axes: blockdiag(Rᵀ, Rᵀ) J
    J6_.topRows<3>().noalias() = RT * state.J[k].topRows<3>();
    J6_.bottomRows<3>().noalias() = RT * state.J[k].bottomRows<3>();
    const auto& vel = state.velocity[k];
    Vector6 e = Vector6::Zero(), de = Vector6::Zero(), a = Vector6::Zero();
    Eigen::Map<const Vector6> kp(kp_in), kd(kd_in);
    if (has_position_) {
      Eigen::Map<const Eigen::Vector3d> p_ref(position), v_ref(position + 3), a_ref(position + 6);
      e.head<3>() = RT * (p_ref - state.position[k]);
      de.head<3>() = RT * (v_ref - vel.head<3>());
      a.head<3>() = RT * a_ref;
    }
    if (has_orientation_) {
      using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
      Eigen::Map<const RowMajor3> R_ref(orientation);
      Eigen::Map<const Eigen::Vector3d> w_ref(orientation + 9), dw_ref(orientation + 12);
      const Eigen::Matrix3d err = R_ref * state.rotation[k].transpose();
      e.tail<3>() = RT * RobotState::log3(err);
      de.tail<3>() = RT * (w_ref - vel.tail<3>());
      a.tail<3>() = RT * dw_ref;
    }
    const Vector6 command = a + kd.cwiseProduct(de) + kp.cwiseProduct(e);
    Vector6 drift;
    drift.head<3>() = RT * state.drift[k].head<3>();
    drift.tail<3>() = RT * state.drift[k].tail<3>();
    for (int i = 0; i < dim; ++i) {
      const int r = rows_[i];
      A.row(i).head(nv_) = J6_.row(r);
      b[i] = command[r] - drift[r];
    }
  }

  int frame_index() const { return index_; }

 private:
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  std::string frame_;
  std::vector<int> rows_;
  Eigen::Matrix3d axes_;
  bool has_position_, has_orientation_;
  int index_ = -1, nv_ = 0;
  RobotState::Matrix6x J6_;
};

}  // namespace wbc
