// The C++ twin of wbc/formulation.py (QPFormulation): the rows of one tick's QP, with τ kept or eliminated,
// written in place into storage allocated once.  Row for row the problem wbc/formulation.py builds:
//
//   minimise    Σ w_i ‖A_i x − b_i‖² + ε ‖x‖²           (H = 2 Σ w AᵀA + 2ε I, g = −2 Σ w Aᵀb)
//   subject to  [M  −Sᵀ  −J_fᵀ] x = −h,   [J_c 0 0] x = rc (active) or λ_c = 0 (broken),   l ≤ C x ≤ u
//
// and with τ eliminated (x = T y + t₀, y = [q̈; λ]): H_y = Tᵀ H T, g_y = Tᵀ (H t₀ + g), C_y = C T with the
// bounds shifted by C t₀, the unactuated dynamics rows and the contact rows as equalities.
//
// How the cost is summed (the same sums as wbc/formulation.py, in another order): row by row, each task row a
// (in the solver's variables: a_y = a_e + a_τ P and b_y = b − a_τ h_a when τ is eliminated, P = [M_a  −J_f,aᵀ]
// the actuated rows of the dynamics) adds 2w a aᵀ to H and −2w b a to g on its nonzero entries only: a
// posture, regularisation or force row touches one entry, a frame or CoM row its span of q̈.  Likewise
// C_y = C_e + C_τ P on the nonzero entries of C_τ (the torque limits: one per row).  The dense products
// Tᵀ H T and C T cost 10–20 times more on a humanoid and gave the same numbers.
#pragma once

#include <memory>
#include <vector>

#include "protocol.hpp"

namespace wbc {

class Formulation {
 public:
  Formulation(RobotState& state, std::vector<std::unique_ptr<Task>> tasks,
              std::vector<std::unique_ptr<Contact>> contacts, std::vector<std::unique_ptr<Constraint>> constraints,
              double regularization, bool eliminate_torques);

  /// Fill every block for the current state (the state is updated first).  Returns false, with nothing
  /// assembled past the rows, when a weight is negative or not finite (``weights_ok``).
  bool assemble(const Tick& tick);

  /// x = [q̈; τ; λ] of a solution of the solver's problem (x = T y + t₀ when τ is eliminated).
  void full_solution(const Eigen::VectorXd& solution, Eigen::Ref<Eigen::VectorXd> x) const;

  /// The solver's inequality rows: C_x, l_x, u_x themselves when τ is kept.
  const Eigen::MatrixXd& solver_C() const { return eliminate_torques ? C : C_x; }
  const Eigen::VectorXd& solver_l() const { return eliminate_torques ? l : l_x; }
  const Eigen::VectorXd& solver_u() const { return eliminate_torques ? u : u_x; }

  /// True when the solver's C is the same every tick (τ kept, every contact and constraint constant).
  bool constant_C() const;

  RobotState& state;
  Layout layout;
  std::vector<std::unique_ptr<Task>> tasks;
  std::vector<std::unique_ptr<Contact>> contacts;
  std::vector<std::unique_ptr<Constraint>> constraints;
  double regularization;
  bool eliminate_torques;
  int nx = 0, n = 0, n_eq = 0, n_in = 0;
  bool weights_ok = true;

  // the rows over x
  Eigen::MatrixXd A_task;
  Eigen::VectorXd b_task, w_task;
  Eigen::MatrixXd Jc, Jf, C_x;
  Eigen::VectorXd rc, l_x, u_x;
  // the solver's problem (over x, or y when eliminated; C, l, u are used only when eliminated)
  Eigen::MatrixXd H, A, C;
  Eigen::VectorXd g, b, l, u;
  // elimination: T = [[I, 0], [P], [0, I]] (P = [M_a  −J_f,aᵀ], na x n, rows nv..nv+na of T), t₀ = [0; h_a; 0]
  Eigen::MatrixXd T;
  Eigen::VectorXd t0;

  std::vector<int> task_row;      // first row of each task in A_task
  std::vector<int> contact_row;   // first row of each contact's forces (within λ, Jc, rc)
  std::vector<int> contact_in;    // first inequality row of each contact
  std::vector<int> constraint_in; // first inequality row of each constraint

 private:
  void contact_equalities(int row0, int force_col0);
  /// Add task i's rows to H and g (see the file comment).
  void add_task(size_t i);
  /// H += w2 a aᵀ (its upper triangle: ``assemble`` mirrors H once all rows are in), g −= w2 b a for the row a
  /// held in row_ on [lo, hi] (solver variables; zero elsewhere), on its nonzero entries; leaves row_ zero.
  void add_row(double w2, double b, int lo, int hi);
  std::vector<Eigen::MatrixXd> C_contact_;
  Eigen::VectorXd row_;  // one cost row in the solver's variables (n)
  std::vector<int> nz_;         // the nonzero entries of row_
};

}  // namespace wbc
