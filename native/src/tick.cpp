#include "tick.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <map>
#include <stdexcept>

namespace wbc {

namespace {

using Clock = std::chrono::steady_clock;
constexpr double GRAM_TRUSTED = 1e-6;  // the smallest ρ² that conditioning takes from the Gram matrix
double seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

template <class Factory>
const Factory& factory(const std::map<std::string, Factory>& registry, const Params& p, const char* what) {
  auto it = registry.find(p.kind);
  if (it == registry.end()) throw std::invalid_argument(std::string("no native ") + what + " of kind '" + p.kind + "'");
  return it->second;
}

}  // namespace

NativeTick::NativeTick(const std::string& model_bytes, const std::vector<Params>& tasks,
                       const std::vector<Params>& contacts, const std::vector<Params>& constraints,
                       double regularization, bool eliminate_torques, const std::string& solver,
                       const SolverSettings& settings, double dt, int weights_offset, int active_offset)
    : state(std::make_unique<RobotState>(model_bytes)),
      solver_(make_solver(solver, settings)),
      dt_(dt),
      weights_offset_(weights_offset),
      active_offset_(active_offset) {
  std::map<std::string, Contact*> by_name;
  BuildContext ctx{by_name};
  std::vector<std::unique_ptr<Contact>> cs;
  for (const auto& p : contacts) {
    cs.push_back(factory(Registry::contacts(), p, "contact")(p, ctx));
    cs.back()->input_offset = p.integer("input_offset");
    by_name[cs.back()->name] = cs.back().get();
  }
  std::vector<std::unique_ptr<Task>> ts;
  for (const auto& p : tasks) {
    ts.push_back(factory(Registry::tasks(), p, "task")(p, ctx));
    ts.back()->input_offset = p.integer("input_offset");
  }
  std::vector<std::unique_ptr<Constraint>> ks;
  for (const auto& p : constraints) {
    ks.push_back(factory(Registry::constraints(), p, "constraint")(p, ctx));
    ks.back()->input_offset = p.integer("input_offset");
  }
  formulation = std::make_unique<Formulation>(*state, std::move(ts), std::move(cs), std::move(ks), regularization,
                                              eliminate_torques);
  constant_C_ = formulation->constant_C();
}

void NativeTick::bind_buffers(const double* inputs, double* states, double* x, double* M_out, double* h_out,
                              double* Jf_out, double* q_last, double* info) {
  for (auto& t : formulation->tasks) t->attach_state(states);
  inputs_ = inputs;
  x_out_ = x;
  M_out_ = M_out;
  h_out_ = h_out;
  Jf_out_ = Jf_out;
  q_last_ = q_last;
  info_ = info;
}

void NativeTick::reset() {
  solver_->reset();
  for (auto& t : formulation->tasks) t->reset();
}

int NativeTick::tick(const Eigen::Ref<const Eigen::VectorXd>& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                     double t) {
  if (!inputs_) throw std::logic_error("NativeTick: buffers not bound");
  if (!(q.allFinite() && v.allFinite() && std::isfinite(t))) return TICK_NONFINITE_STATE;
  Eigen::Map<Eigen::VectorXd>(q_last_, state->nq) = q;
  Formulation& f = *formulation;
  Tick tick;
  tick.t = t;
  tick.dt = dt_;
  tick.inputs = inputs_;
  for (size_t i = 0; i < f.tasks.size(); ++i) f.tasks[i]->weight = inputs_[weights_offset_ + i];
  for (size_t i = 0; i < f.contacts.size(); ++i) f.contacts[i]->active = inputs_[active_offset_ + i] != 0.0;
  result_ = SolveResult();
  const auto t0 = Clock::now();
  state->update(q, v);
  const auto t1 = Clock::now();
  const bool weights_ok = f.assemble(tick);
  const auto t2 = Clock::now();
  timings_ = {seconds(t0, t1), seconds(t1, t2), 0.0};
  info_[INFO_UPDATE] = timings_[0];
  info_[INFO_ASSEMBLY] = timings_[1];
  info_[INFO_SOLVE] = 0.0;
  info_[INFO_ITERATIONS] = 0.0;
  // mirror M, h, J_f into Python's arrays (row-major)
  const int nv = state->nv, nf = f.layout.nf;
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  Eigen::Map<RowMajor>(M_out_, nv, nv) = state->M;
  Eigen::Map<Eigen::VectorXd>(h_out_, nv) = state->h;
  Eigen::Map<RowMajor>(Jf_out_, nf, nv) = f.Jf;
  if (!weights_ok) return TICK_INVALID_WEIGHT;
  const double check = f.b_task.sum() + f.b.sum();  // one test for a NaN or an inf anywhere (as in Python)
  if (check - check != 0.0) return TICK_NONFINITE_REFERENCE;
  result_ = solver_->solve(f.H, f.g, f.A, f.b, f.solver_C(), f.solver_l(), f.solver_u(), constant_C_);
  const auto t3 = Clock::now();
  timings_[2] = seconds(t2, t3);
  info_[INFO_SOLVE] = timings_[2];
  info_[INFO_ITERATIONS] = result_.iterations;
  if (!result_.ok) return TICK_SOLVER_FAILED;
  Eigen::Map<Eigen::VectorXd> x(x_out_, f.nx);
  f.full_solution(solver_->x(), x);
  const double s = x.sum();
  if (s - s != 0.0) return TICK_NONFINITE_SOLUTION;
  return TICK_OK;
}

std::vector<int> NativeTick::primary_pieces(double weight_ratio) const {
  const Formulation& f = *formulation;
  const int nv = state->nv, n_contacts = static_cast<int>(f.contacts.size());
  double w_max = 0.0;
  for (const auto& t : f.tasks) w_max = std::max(w_max, t->weight);
  std::vector<int> pieces;
  for (int i = 0; i < n_contacts; ++i)
    if (f.contacts[i]->active && f.contacts[i]->dim > 0) pieces.push_back(i);
  for (size_t j = 0; j < f.tasks.size(); ++j) {
    const Task& t = *f.tasks[j];
    if (t.dim > 0 && t.weight > 0.0 && t.weight >= weight_ratio * w_max &&
        f.A_task.block(f.task_row[j], 0, t.dim, nv).any())
      pieces.push_back(n_contacts + static_cast<int>(j));
  }
  return pieces;
}

double NativeTick::conditioning(double weight_ratio, double structural_rank) const {
  const Formulation& f = *formulation;
  const int nv = state->nv, n_contacts = static_cast<int>(f.contacts.size());
  conditioning_method_ = 0;
  const std::vector<int> pieces = primary_pieces(weight_ratio);
  if (pieces.empty()) return 1.0;
  const auto known = design_ranks_.find(pieces);
  if (known == design_ranks_.end()) return -1.0;
  const int design_rank = known->second;
  int rows = 0;
  for (int p : pieces) rows += p < n_contacts ? f.contacts[p]->dim : f.tasks[p - n_contacts]->dim;
  Eigen::MatrixXd B(rows, nv);
  int r = 0;
  for (int p : pieces) {
    if (p < n_contacts) {
      const int n = f.contacts[p]->dim;
      B.middleRows(r, n) = f.Jc.middleRows(f.contact_row[p], n);
      r += n;
    } else {
      const int n = f.tasks[p - n_contacts]->dim;
      B.middleRows(r, n) = f.A_task.block(f.task_row[p - n_contacts], 0, n, nv);
      r += n;
    }
  }
  // σ² are the eigenvalues of the smaller Gram matrix (B Bᵀ or Bᵀ B), several times cheaper than an SVD of B;
  // their absolute error is about ε λ_max, so σ_r² (the r-th largest, the smaller ones being the rows'
  // structural zeros) is trusted only when it is at least GRAM_TRUSTED λ_max (ρ ≥ 1e-3, then exact to about
  // 1e-10 relative); below, a direction nearly lost, the SVD decides
  if (design_rank > 0) {
    const Eigen::MatrixXd G = rows <= nv ? Eigen::MatrixXd(B * B.transpose()) : Eigen::MatrixXd(B.transpose() * B);
    const Eigen::VectorXd lambda =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(G, Eigen::EigenvaluesOnly).eigenvalues();  // ascending
    const Eigen::Index m = lambda.size();
    const double l_max = lambda[m - 1], l_r = lambda[m - std::min<Eigen::Index>(design_rank, m)];
    if (!(l_max > 0.0)) return 1.0;
    conditioning_method_ = 1;
    if (l_r >= GRAM_TRUSTED * l_max) return std::sqrt(l_r / l_max);
  }
  conditioning_method_ = 2;
  const Eigen::VectorXd sv = Eigen::JacobiSVD<Eigen::MatrixXd>(B).singularValues();  // descending
  if (!(sv.size() > 0) || sv[0] <= 0.0) return 1.0;
  Eigen::Index i = 0;
  if (design_rank > 0) {
    i = std::min<Eigen::Index>(design_rank, sv.size()) - 1;
  } else {  // unknown (or 0): the smallest σ above the structural cut
    for (Eigen::Index k = 0; k < sv.size(); ++k)
      if (sv[k] > structural_rank * sv[0]) i = k;
  }
  return sv[i] / sv[0];
}

}  // namespace wbc
