// SwingFootTask (tasks/swing_foot_task.py): FrameTask's rows (frame_task.hpp) with the reference computed here
// from the swing's parameters, for lift-off t₀, touch-down t₁, T = t₁ − t₀, x = (t − t₀) / T clipped to [0, 1]:
//
//   p(t) = p₀ + (p₁ − p₀) s(x) + h b(x) ẑ,   ṗ and p̈ the exact derivatives (÷ T, ÷ T²)
//
// with s the minimum-jerk profile and b the apex bump of tasks/profiles.py.  p₀ is given, or captured at the
// first tick at or after t₀ (the foot's position then); before a capture the reference is the foot's current
// pose with zero velocity and acceleration (zero error, velocity damped).  The orientation reference (angular
// rows only) is the given one, else the foot's orientation captured at lift-off, else its current one.
//
// Params: FrameTask's (frame, rows, axes, has_position = 1, has_orientation), lift_off, touch_down (s),
// target (3, WORLD, m), apex_height (m), has_given_orientation, given_orientation (3 x 3), state_offset.
// State (the Python task's ``capture`` is a view of it): p₀ (3, m), R₀ (9, row-major), has p₀, has R₀ (0 or 1).
// Inputs per tick: kp, kd (6 each, 1/s², 1/s), as FrameTask's.
#include <algorithm>

#include "frame_task.hpp"

namespace wbc {

namespace {

// (s, s', s'') of the minimum-jerk profile 10x³ − 15x⁴ + 6x⁵ (tasks/profiles.py: minimum_jerk)
Eigen::Vector3d minimum_jerk(double x) {
  if (x <= 0.0) return {0.0, 0.0, 0.0};
  if (x >= 1.0) return {1.0, 0.0, 0.0};
  const double x2 = x * x, y = 1.0 - x;
  return {x2 * x * (10.0 - 15.0 * x + 6.0 * x2), 30.0 * x2 * y * y, 60.0 * x * y * (1.0 - 2.0 * x)};
}

// (b, b', b'') of the apex bump 64 x³ (1 − x)³ (tasks/profiles.py: apex_bump)
Eigen::Vector3d apex_bump(double x) {
  if (x <= 0.0 || x >= 1.0) return {0.0, 0.0, 0.0};
  const double y = 1.0 - x;
  return {64.0 * x * x * x * y * y * y, 192.0 * x * x * y * y * (y - x), 384.0 * x * y * (y * y - 3.0 * x * y + x * x)};
}

}  // namespace

class SwingFootTask : public FrameTask {
 public:
  SwingFootTask(const Params& p, const BuildContext& ctx)
      : FrameTask(p, ctx),
        lift_off_(p.num("lift_off")),
        touch_down_(p.num("touch_down")),
        apex_height_(p.num("apex_height")),
        target_(p.vec("target", 3)),
        has_given_orientation_(p.flag("has_given_orientation")),
        given_orientation_(p.mat("given_orientation", 3, 3)),
        state_offset_(p.integer("state_offset")) {}

  void attach_state(double* states) override { capture_ = states + state_offset_; }

  void reset() override {}  // the Python task's reset clears its capture, which is this state

  void fill(const RobotState& state, const Tick& tick, Rows A, VecRef b) override {
    const int k = frame_index();
    using RowMajor3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    Eigen::Map<Eigen::Vector3d> p0(capture_);
    Eigen::Map<RowMajor3> R0(capture_ + 3);
    double& has_p0 = capture_[12];
    double& has_R0 = capture_[13];
    if (tick.t >= lift_off_) {
      if (has_p0 == 0.0) p0 = state.position[k], has_p0 = 1.0;
      if (has_R0 == 0.0) R0 = state.rotation[k], has_R0 = 1.0;
    }
    double refs[24] = {0.0};  // p_ref, v_ref, a_ref, R_ref (row-major), ω_ref, ω̇_ref: FrameTask's layout
    Eigen::Map<Eigen::Vector3d> p_ref(refs), v_ref(refs + 3), a_ref(refs + 6);
    Eigen::Map<RowMajor3> R_ref(refs + 9);
    if (has_p0 == 0.0) {
      p_ref = state.position[k];  // held where the stance leaves the foot
    } else {
      const double T = touch_down_ - lift_off_;
      const double x = (tick.t - lift_off_) / T;
      const Eigen::Vector3d s = minimum_jerk(x), bump = apex_bump(x);
      const Eigen::Vector3d d = target_ - p0;
      p_ref = p0 + d * s[0];
      v_ref = d * (s[1] / T);
      a_ref = d * (s[2] / (T * T));
      p_ref[2] += apex_height_ * bump[0];
      v_ref[2] += apex_height_ * bump[1] / T;
      a_ref[2] += apex_height_ * bump[2] / (T * T);
    }
    if (has_given_orientation_) R_ref = given_orientation_;
    else if (has_R0 != 0.0) R_ref = R0;
    else R_ref = state.rotation[k];
    const double* gains = tick.inputs + input_offset;
    fill_rows(state, gains, gains + 6, refs, refs + 9, A, b);
  }

 private:
  double lift_off_, touch_down_, apex_height_;
  Eigen::Vector3d target_;
  bool has_given_orientation_;
  Eigen::Matrix3d given_orientation_;
  int state_offset_;
  double* capture_ = nullptr;
};

WBC_REGISTER_TASK("SwingFootTask", SwingFootTask);

}  // namespace wbc
