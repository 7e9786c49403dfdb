// QP back ends of the native tick, the counterparts of wbc/solvers.py:
//   minimise ½ xᵀH x + gᵀx  s.t.  A x = b,  l ≤ C x ≤ u  (±inf allowed in l, u).
//
// - ProxsuiteSolver: proxsuite's dense ProxQP with the settings of the Python wbc.solvers.ProxsuiteSolver,
//   handed over when the tick is built (SolverSettings: eps_abs, max_iter, max_iter_in, the duality-gap
//   tolerance; eps_rel 0), built once at the first solve from the equality-constrained initial guess, then
//   updated (C only when it changed) and warm-started from the previous solution; a failed warm solve is
//   retried once cold; after a failure the next solve is cold.
// - EiquadprogSolver: eiquadprog-fast (TSID's Goldfarb-Idnani active-set solver).  It needs a definite H:
//   H + 1e-10 I is solved (wbc.solvers' PD_EPSILON, the ε its quadprog and DAQP back ends add); each
//   two-sided row becomes two one-sided rows, and a side whose bound is infinite (±1e20 or beyond) is left
//   out (it is never active; a side past ±1e20 the other way stands as ±1e20).  Rows of A
//   that are all zero with b = 0 (0 = 0) are left out; when eiquadprog still refuses the equalities as
//   dependent (several point contacts on one rigid body), proxsuite (its default settings, warm-started across
//   such solves) solves the same problem, and the solver's status string says so.  Each solve
//   first tries the active set of the last one: the equality-constrained QP with those inequalities held is
//   solved through its KKT system, and kept when it satisfies every optimality condition (iterations 0);
//   else eiquadprog solves from scratch (a tick whose active set changed).  On these robots the active set
//   rarely changes from one tick to the next, and the KKT solve costs 0.3 (Talos) to 0.75 (the free Panda) of
//   eiquadprog's solve from scratch.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>

namespace wbc {

/// The settings of wbc.solvers.ProxsuiteSolver (its defaults here; wbc/native.py passes the Python object's).
struct SolverSettings {
  double eps_abs = 1e-10;  // absolute primal and dual residual tolerance
  int max_iter = 300;      // outer (proximal) iterations
  int max_iter_in = 20;    // inner iterations per outer one
  double eps_gap = 1e-6;   // absolute duality-gap tolerance (the cost's units)
};

struct SolveResult {
  bool ok = false;
  int iterations = 0;
  std::string status;  // the back end's status name (proxsuite's as its Python binding prints it)
};

class Solver {
 public:
  virtual ~Solver() = default;
  virtual std::string name() const = 0;
  /// Solve; ``C_unchanged`` says C is the matrix of the previous call.  The solution is ``x()``.
  virtual SolveResult solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                            const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& l,
                            const Eigen::VectorXd& u, bool C_unchanged) = 0;
  virtual const Eigen::VectorXd& x() const = 0;
  /// Drop warm-start data.
  virtual void reset() {}
};

/// ``name``: "proxsuite" or "eiquadprog"; std::invalid_argument otherwise.
std::unique_ptr<Solver> make_solver(const std::string& name, const SolverSettings& settings = SolverSettings());

/// wbc.solvers.BIG: stands for an infinite bound.
constexpr double BIG = 1e20;
/// wbc.solvers.QpsolversSolver.PD_EPSILON.
constexpr double PD_EPSILON = 1e-10;

}  // namespace wbc
