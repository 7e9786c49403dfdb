#include "solvers.hpp"

#include <Eigen/Cholesky>
#include <eiquadprog/eiquadprog-fast.hpp>
#include <proxsuite/proxqp/dense/dense.hpp>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>
#include <vector>

namespace wbc {

namespace {

namespace pq = proxsuite::proxqp;

std::string proxsuite_status(pq::QPSolverOutput s) {
  switch (s) {
    case pq::QPSolverOutput::PROXQP_SOLVED: return "PROXQP_SOLVED";
    case pq::QPSolverOutput::PROXQP_MAX_ITER_REACHED: return "PROXQP_MAX_ITER_REACHED";
    case pq::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE: return "PROXQP_PRIMAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE: return "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE";
    case pq::QPSolverOutput::PROXQP_DUAL_INFEASIBLE: return "PROXQP_DUAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_NOT_RUN: return "PROXQP_NOT_RUN";
  }
  return "PROXQP_UNKNOWN";
}

class ProxsuiteSolver : public Solver {
 public:
  explicit ProxsuiteSolver(const SolverSettings& settings) : settings_(settings) {}
  std::string name() const override { return "proxsuite"; }

  void reset() override { qp_.reset(); }

  SolveResult solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                    const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& l,
                    const Eigen::VectorXd& u, bool C_unchanged) override {
    l_ = l.cwiseMax(-BIG).cwiseMin(BIG);
    u_ = u.cwiseMax(-BIG).cwiseMin(BIG);
    const bool warm = static_cast<bool>(qp_);
    if (warm) {
      if (C_unchanged)
        qp_->update(H, g, A, b, proxsuite::nullopt, l_, u_);
      else
        qp_->update(H, g, A, b, C, l_, u_);
    } else {
      cold(H, g, A, b, C);
    }
    qp_->solve();
    int iterations = static_cast<int>(qp_->results.info.iter);
    if (warm && qp_->results.info.status != pq::QPSolverOutput::PROXQP_SOLVED) {
      cold(H, g, A, b, C);  // one cold retry before reporting a failure
      qp_->solve();
      iterations += static_cast<int>(qp_->results.info.iter);
    }
    SolveResult out;
    out.ok = qp_->results.info.status == pq::QPSolverOutput::PROXQP_SOLVED;
    out.iterations = iterations;
    out.status = proxsuite_status(qp_->results.info.status);
    x_ = qp_->results.x;
    if (out.ok)
      qp_->settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    else
      qp_.reset();  // do not warm start from a failed solve
    return out;
  }

  const Eigen::VectorXd& x() const override { return x_; }

 private:
  void cold(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A, const Eigen::VectorXd& b,
            const Eigen::MatrixXd& C) {
    qp_ = std::make_unique<pq::dense::QP<double>>(H.rows(), A.rows(), C.rows());
    auto& s = qp_->settings;
    s.eps_abs = settings_.eps_abs;
    s.eps_rel = 0.0;
    s.max_iter = settings_.max_iter;
    s.max_iter_in = settings_.max_iter_in;
    s.verbose = false;
    // also stop on the duality gap (wbc.solvers.ProxsuiteSolver: without it a warm start after a bound was only
    // relaxed is accepted after 0 iterations with a stale solution)
    s.check_duality_gap = true;
    s.eps_duality_gap_abs = settings_.eps_gap;
    s.eps_duality_gap_rel = 0.0;
    s.initial_guess = pq::InitialGuessStatus::EQUALITY_CONSTRAINED_INITIAL_GUESS;
    qp_->init(H, g, A, b, C, l_, u_);
  }

  SolverSettings settings_;
  std::unique_ptr<pq::dense::QP<double>> qp_;
  Eigen::VectorXd l_, u_, x_;
};

class EiquadprogSolver : public Solver {
 public:
  std::string name() const override { return "eiquadprog"; }

  SolveResult solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& g, const Eigen::MatrixXd& A,
                    const Eigen::VectorXd& b, const Eigen::MatrixXd& C, const Eigen::VectorXd& l,
                    const Eigen::VectorXd& u, bool C_unchanged) override {
    const Eigen::Index n = H.rows(), n_in = C.rows();
    Hd_ = H;
    Hd_.diagonal().array() += PD_EPSILON;
    // equalities CE x + ce0 = 0, without the 0 = 0 rows
    Eigen::Index n_eq = 0;
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      if (b[i] != 0.0 || !A.row(i).isZero(0.0)) ++n_eq;
    if (CE_.rows() != n_eq || CE_.cols() != n) {
      CE_.resize(n_eq, n);
      ce0_.resize(n_eq);
    }
    for (Eigen::Index i = 0, k = 0; i < A.rows(); ++i) {
      if (b[i] == 0.0 && A.row(i).isZero(0.0)) continue;
      CE_.row(k) = A.row(i);
      ce0_[k] = -b[i];
      ++k;
    }
    // inequalities CI x + ci0 >= 0: C x − l >= 0 and −C x + u >= 0, for the finite bounds only (an infinite
    // one is never active: leaving it out changes nothing but the work of each iteration)
    sides_.clear();
    for (Eigen::Index i = 0; i < n_in; ++i) {
      if (l[i] > -BIG) sides_.push_back(static_cast<int>(i + 1));
      if (u[i] < BIG) sides_.push_back(-static_cast<int>(i + 1));
    }
    const Eigen::Index m = static_cast<Eigen::Index>(sides_.size());
    const bool sides_changed = sides_ != last_sides_;  // then the guess names rows of another CI
    if (CI_.rows() != m || CI_.cols() != n || sides_changed) {
      CI_.resize(m, n);
      ci0_.resize(m);
      C_unchanged = false;
      last_sides_ = sides_;
    }
    for (Eigen::Index k = 0; k < m; ++k) {
      const int side = sides_[static_cast<size_t>(k)];
      const Eigen::Index i = std::abs(side) - 1;
      if (side > 0) {
        if (!C_unchanged || !C_filled_) CI_.row(k) = C.row(i);
        ci0_[k] = -std::min(l[i], BIG);
      } else {
        if (!C_unchanged || !C_filled_) CI_.row(k) = -C.row(i);
        ci0_[k] = std::max(u[i], -BIG);
      }
    }
    C_filled_ = true;
    if (n_ != n || n_eq_ != n_eq || n_in_ != m) {
      qp_.reset(n, n_eq, m);
      n_ = n;
      n_eq_ = n_eq;
      n_in_ = m;
    }
    x_.resize(n);
    SolveResult out;
    if (!guess_valid_ || sides_changed) guess_.clear();
    if (guess_valid_ && solve_on_guess(g)) {
      out.ok = true;
      out.iterations = 0;
      out.status = "EIQUADPROG_FAST_OPTIMAL";
      return out;
    }
    const auto status = qp_.solve_quadprog(Hd_, g, CE_, ce0_, CI_, ci0_, x_);
    out.ok = status == eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL;
    out.iterations = qp_.getIteratios();
    guess_valid_ = out.ok;
    if (status == eiquadprog::solvers::EIQUADPROG_FAST_REDUNDANT_EQUALITIES) {
      // dependent equality rows (several point contacts on one rigid body): proxsuite takes them
      if (!redundant_) redundant_ = std::make_unique<ProxsuiteSolver>(SolverSettings());
      const SolveResult r = redundant_->solve(H, g, A, b, C, l, u, false);
      out.ok = r.ok;
      out.iterations += r.iterations;
      out.status = "EIQUADPROG_FAST_REDUNDANT_EQUALITIES, then proxsuite: " + r.status;
      x_ = redundant_->x();
      return out;
    }
    if (out.ok) {  // the next solve first tries this active set
      guess_.clear();
      const auto& active = qp_.getActiveSet();
      for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(qp_.getActiveSetSize()); ++k)
        if (active[k] >= 0) guess_.push_back(active[k]);
    }
    switch (status) {
      case eiquadprog::solvers::EIQUADPROG_FAST_OPTIMAL: out.status = "EIQUADPROG_FAST_OPTIMAL"; break;
      case eiquadprog::solvers::EIQUADPROG_FAST_INFEASIBLE: out.status = "EIQUADPROG_FAST_INFEASIBLE"; break;
      case eiquadprog::solvers::EIQUADPROG_FAST_UNBOUNDED: out.status = "EIQUADPROG_FAST_UNBOUNDED"; break;
      case eiquadprog::solvers::EIQUADPROG_FAST_MAX_ITER_REACHED: out.status = "EIQUADPROG_FAST_MAX_ITER_REACHED"; break;
      case eiquadprog::solvers::EIQUADPROG_FAST_REDUNDANT_EQUALITIES:
        out.status = "EIQUADPROG_FAST_REDUNDANT_EQUALITIES";
        break;
    }
    return out;
  }

  void reset() override {
    guess_valid_ = false;
    guess_.clear();
    if (redundant_) redundant_->reset();
  }

  const Eigen::VectorXd& x() const override { return x_; }

 private:
  /// The QP with its equalities and the inequalities of guess_ held as equalities, solved through its KKT
  /// system (H = L Lᵀ, Nᵀ the held rows' normals, Y = L⁻¹Nᵀ, w = L⁻¹g: YᵀY μ = Yᵀw − n₀, x = L⁻ᵀ(Yμ − w),
  /// for the Lagrangian ½xᵀHx + gᵀx − μᵀ(Nx + n₀)).  True, with x_ written, when x is the QP's optimum: every
  /// other inequality holds and every held inequality's multiplier is ≥ 0 (the optimality conditions of a
  /// convex QP; H + εI is definite, so the optimum is unique and the one eiquadprog finds).  False when the
  /// held rows are dependent or a condition fails by more than rounding: eiquadprog then solves from scratch.
  bool solve_on_guess(const Eigen::VectorXd& g) {
    const Eigen::Index n = Hd_.rows(), n_eq = CE_.rows();
    const Eigen::Index n_held = static_cast<Eigen::Index>(guess_.size()), k = n_eq + n_held;
    if (k > n) return false;
    llt_.compute(Hd_);
    if (llt_.info() != Eigen::Success) return false;
    Y_.resize(n, k);
    n0_.resize(k);
    Y_.leftCols(n_eq) = CE_.transpose();
    n0_.head(n_eq) = ce0_;
    for (Eigen::Index j = 0; j < n_held; ++j) {
      Y_.col(n_eq + j) = CI_.row(guess_[static_cast<size_t>(j)]).transpose();
      n0_[n_eq + j] = ci0_[guess_[static_cast<size_t>(j)]];
    }
    llt_.matrixL().solveInPlace(Y_);
    w_ = g;
    llt_.matrixL().solveInPlace(w_);
    mu_ = -n0_;
    if (k > 0) {
      S_.resize(k, k);
      S_.setZero();
      S_.selfadjointView<Eigen::Lower>().rankUpdate(Y_.transpose());
      mu_.noalias() += Y_.transpose() * w_;
      llt_S_.compute(S_);
      if (llt_S_.info() != Eigen::Success) return false;
      const auto diagonal = llt_S_.matrixLLT().diagonal();
      if (!(diagonal.minCoeff() > 1e-7 * diagonal.maxCoeff())) return false;  // (nearly) dependent rows
      llt_S_.solveInPlace(mu_);
    }
    x_ = -w_;
    if (k > 0) x_.noalias() += Y_ * mu_;
    llt_.matrixU().solveInPlace(x_);
    if (!x_.allFinite()) return false;
    // the held rows hold (to rounding): else the KKT system was too ill-conditioned to trust
    for (Eigen::Index i = 0; i < n_eq; ++i)
      if (std::abs(CE_.row(i).dot(x_) + ce0_[i]) > HELD_TOLERANCE * (1.0 + std::abs(ce0_[i]))) return false;
    const double mu_scale = 1.0 + (n_held > 0 ? mu_.tail(n_held).cwiseAbs().maxCoeff() : 0.0);
    for (Eigen::Index j = 0; j < n_held; ++j)
      if (mu_[n_eq + j] < -GUESS_TOLERANCE * mu_scale) return false;
    slack_ = ci0_;
    slack_.noalias() += CI_ * x_;
    held_.assign(static_cast<size_t>(CI_.rows()), 0);
    for (int i : guess_) held_[static_cast<size_t>(i)] = 1;
    for (Eigen::Index i = 0; i < CI_.rows(); ++i) {
      const double scale = 1.0 + std::abs(ci0_[i]);
      if (held_[static_cast<size_t>(i)] ? std::abs(slack_[i]) > HELD_TOLERANCE * scale
                                        : slack_[i] < -GUESS_TOLERANCE * scale)
        return false;
    }
    return true;
  }

  /// How far (relative) a slack or a multiplier may fall below 0 and still count as rounding.
  static constexpr double GUESS_TOLERANCE = 1e-10;
  /// How far (relative) a held row may miss its bound, once solved (an ill-conditioned KKT system misses more).
  static constexpr double HELD_TOLERANCE = 1e-9;

  eiquadprog::solvers::EiquadprogFast qp_;
  Eigen::MatrixXd Hd_, CE_, CI_;
  Eigen::VectorXd ce0_, ci0_, x_;
  Eigen::Index n_ = -1, n_eq_ = -1, n_in_ = -1;
  bool C_filled_ = false;
  std::vector<int> sides_, last_sides_;  // the one-sided rows: +(i+1) for C_i x ≥ l_i, −(i+1) for C_i x ≤ u_i
  // the active set of the last solve, tried first (solve_on_guess): rows of CI, while its rows (sides_) stay
  std::vector<int> guess_;
  bool guess_valid_ = false;
  std::vector<char> held_;
  Eigen::LLT<Eigen::MatrixXd> llt_, llt_S_;
  Eigen::MatrixXd Y_, S_;
  Eigen::VectorXd w_, n0_, mu_, slack_;
  std::unique_ptr<ProxsuiteSolver> redundant_;  // solves what eiquadprog refuses for dependent equality rows
};

}  // namespace

std::unique_ptr<Solver> make_solver(const std::string& name, const SolverSettings& settings) {
  if (name == "proxsuite") return std::make_unique<ProxsuiteSolver>(settings);
  if (name == "eiquadprog") return std::make_unique<EiquadprogSolver>();
  throw std::invalid_argument("unknown native QP back end '" + name + "'; choose proxsuite or eiquadprog");
}

}  // namespace wbc
