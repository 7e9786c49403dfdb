// One control tick in C++: the pinocchio pass, the assembly, the solve and the read-out, behind one call
// (wbc/native.py drives it; wbc/qp_controller.py maps its status codes to wbc.Status and runs the rare
// fallbacks in Python).
//
// Per tick Python fills the input buffer (layout in wbc/native.py: t, the task weights, the contacts'
// active flags, then each piece's own inputs) and calls ``tick(q, v, t)``; the tick first checks that q and
// v are finite (else nothing runs: TICK_NONFINITE_STATE) and copies q into the bound ``q_last`` buffer (the
// last finite configuration, for the safe torque); the solution x = [q̈; τ; λ] is written into the output
// buffer, M, h and J_f into Python's own arrays (the Python formulation's ``state.M``, ``state.h``, ``Jf``),
// so that its ``dynamics_residual`` holds on either path, and the tick's timings and iterations into the
// ``info`` buffer.
#pragma once

#include <array>
#include <chrono>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "formulation.hpp"
#include "solvers.hpp"

namespace wbc {

/// The status codes of ``NativeTick::tick`` (wbc/native.py names them).
enum TickStatus : int {
  TICK_OK = 0,
  TICK_INVALID_WEIGHT = 1,       // a weight is negative or not finite (nothing solved)
  TICK_NONFINITE_REFERENCE = 2,  // a task target or a contact row is NaN/inf (nothing solved)
  TICK_SOLVER_FAILED = 3,        // the solver failed (after its cold retry): Python relaxes
  TICK_NONFINITE_SOLUTION = 4,   // the solver returned NaN/inf
  TICK_NONFINITE_STATE = 5,      // q or v holds a NaN or an inf (nothing run, q_last untouched)
  TICK_UNUSUAL_MEASUREMENT = 6,  // (the binding's run_record only) the measured forces are not a dict of C-contiguous
                                 // float64 3-vectors of finite numbers: nothing written or run
};

/// The entries of the ``info`` buffer a tick writes.
/// (INFO_INPUTS, the seconds spent writing the inputs, is written by the binding, native/src/module.cpp.)
enum TickInfo : int {
  INFO_UPDATE = 0, INFO_ASSEMBLY = 1, INFO_SOLVE = 2, INFO_ITERATIONS = 3, INFO_INPUTS = 4, INFO_SIZE = 5
};

class NativeTick {
 public:
  /// ``weights_offset``, ``active_offset``: where the weights and active flags sit in the input buffer;
  /// ``settings``: the proxsuite settings; ``dt`` the control period (s).
  NativeTick(const std::string& model_bytes, const std::vector<Params>& tasks, const std::vector<Params>& contacts,
             const std::vector<Params>& constraints, double regularization, bool eliminate_torques,
             const std::string& solver, const SolverSettings& settings, double dt, int weights_offset,
             int active_offset);

  /// Bind the buffers the tick reads and writes (owned by Python, kept alive by the binding): ``q_last``
  /// (nq) receives each finite q, ``info`` (INFO_SIZE) the seconds of the pinocchio pass, the assembly and
  /// the solve, and the solver's iterations (TickInfo).
  void bind_buffers(const double* inputs, double* states, double* x, double* M_out, double* h_out, double* Jf_out,
                    double* q_last, double* info);

  /// One tick at (q, v) and time t (s); returns a TickStatus.
  int tick(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v, double t);

  /// The pieces whose rows are primary at the last assembled tick, numbered as wbc/conditioning.py's
  /// ``primary_pieces``: contact i as i, task j as contacts.size() + j.  The active contacts with rows, and the
  /// tasks with a weight > 0, at least ``weight_ratio`` times the largest task weight and a q̈ block not zero.
  std::vector<int> primary_pieces(double weight_ratio) const;

  /// ρ = σ_r / σ_max of the primary rows of the last assembled tick, r their design rank, as
  /// ``QPController.conditioning`` computes it (wbc/conditioning.py); 1 when there are no primary rows or
  /// σ_max = 0; −1 when no design rank was given for these pieces (``set_design_rank``).  Dimensionless.  From
  /// the eigenvalues of the rows' Gram matrix when they settle it (σ_r² at least GRAM_TRUSTED σ_max²), else
  /// from an SVD; a design rank given as −1 (unknown) takes the smallest σ above ``structural_rank`` σ_max,
  /// from the SVD.  ``conditioning_method`` says which decided.
  double conditioning(double weight_ratio, double structural_rank) const;

  /// Keep r (−1: unknown) as the design rank of the rows of ``pieces`` (numbered as ``primary_pieces``).
  void set_design_rank(const std::vector<int>& pieces, int rank) { design_ranks_[pieces] = rank; }

  /// How the last ``conditioning`` was decided: 0 not at all (no rows, no design rank, or σ_max = 0 in the
  /// Gram matrix), 1 the Gram matrix, 2 the SVD.
  int conditioning_method() const { return conditioning_method_; }

  void reset();

  /// Seconds spent in the last tick's pinocchio pass, assembly and solve.
  std::array<double, 3> timings() const { return timings_; }
  int iterations() const { return result_.iterations; }
  const std::string& solver_status() const { return result_.status; }
  std::string solver_name() const { return solver_->name(); }

  std::unique_ptr<RobotState> state;
  std::unique_ptr<Formulation> formulation;

 private:
  std::unique_ptr<Solver> solver_;
  double dt_;
  int weights_offset_, active_offset_;
  bool constant_C_;
  const double* inputs_ = nullptr;
  double* x_out_ = nullptr;
  double* M_out_ = nullptr;
  double* h_out_ = nullptr;
  double* Jf_out_ = nullptr;
  double* q_last_ = nullptr;
  double* info_ = nullptr;
  SolveResult result_;
  std::array<double, 3> timings_{0.0, 0.0, 0.0};
  std::map<std::vector<int>, int> design_ranks_;  // by primary pieces (set_design_rank)
  mutable int conditioning_method_ = 0;
};

}  // namespace wbc
