#include "formulation.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace wbc {

Formulation::Formulation(RobotState& st, std::vector<std::unique_ptr<Task>> tasks_in,
                         std::vector<std::unique_ptr<Contact>> contacts_in,
                         std::vector<std::unique_ptr<Constraint>> constraints_in, double reg, bool eliminate)
    : state(st),
      tasks(std::move(tasks_in)),
      contacts(std::move(contacts_in)),
      constraints(std::move(constraints_in)),
      regularization(reg),
      eliminate_torques(eliminate) {
  const int nv = state.nv;
  const int na = state.floating_base ? nv - 6 : nv;
  layout.nv = nv;
  layout.na = na;
  int offset = 0;
  for (auto& c : contacts) {
    layout.contact_offsets[c->name] = offset;
    layout.contact_dims[c->name] = c->dim;
    contact_row.push_back(offset);
    offset += c->dim;
  }
  layout.nf = offset;
  for (auto& c : contacts) c->bind(layout, state);
  for (auto& t : tasks) t->bind(layout, state);
  for (auto& c : constraints) c->bind(layout, state);
  nx = layout.nx();
  const int nf = layout.nf;
  int rows = 0;
  for (auto& t : tasks) {
    task_row.push_back(rows);
    rows += t->dim;
  }
  int row_in = 0;
  for (auto& c : contacts) {
    contact_in.push_back(row_in);
    row_in += c->n_in;
    C_contact_.push_back(Eigen::MatrixXd::Zero(c->n_in, c->dim));
  }
  for (auto& c : constraints) {
    constraint_in.push_back(row_in);
    row_in += c->n_in;
  }
  n_in = row_in;
  A_task.setZero(rows, nx);
  b_task.setZero(rows);
  w_task.setZero(rows);
  Jc.setZero(nf, nv);
  Jf.setZero(nf, nv);
  rc.setZero(nf);
  C_x.setZero(n_in, nx);
  l_x.setZero(n_in);
  u_x.setZero(n_in);
  if (eliminate_torques) {
    n = nv + nf;
    n_eq = (nv - na) + nf;
    T.setZero(nx, n);
    T.topLeftCorner(nv, nv).setIdentity();
    T.bottomRightCorner(nf, nf).setIdentity();
    t0.setZero(nx);
    C.setZero(n_in, n);
  } else {
    n = nx;
    n_eq = nv + nf;
  }
  H.setZero(n, n);
  g.setZero(n);
  row_.setZero(n);
  nz_.reserve(static_cast<size_t>(n));
  A.setZero(n_eq, n);
  b.setZero(n_eq);
  if (eliminate_torques) {
    l.setZero(n_in);
    u.setZero(n_in);
  }
  if (!eliminate_torques) A.block(nv - na, layout.tau(), na, na) = -Eigen::MatrixXd::Identity(na, na);
}

bool Formulation::constant_C() const {
  if (eliminate_torques) return false;
  for (auto& c : contacts)
    if (!c->constant_matrix) return false;
  for (auto& c : constraints)
    if (!c->constant_matrix) return false;
  return true;
}

bool Formulation::assemble(const Tick& tick) {
  const int nv = layout.nv, na = layout.na, nf = layout.nf;
  for (size_t i = 0; i < tasks.size(); ++i) {
    Task& t = *tasks[i];
    const int r = task_row[i];
    const int c = t.col_start, k = t.col_count < 0 ? nx - c : t.col_count;
    auto rows = A_task.middleRows(r, t.dim);
    rows.middleCols(c, k).setZero();  // a task writes its own columns only (Task::col_start)
    t.fill(state, tick, rows, b_task.segment(r, t.dim));
    w_task.segment(r, t.dim).setConstant(t.weight);
  }
  // as wbc/formulation.py: every row weight >= 0 and their sum finite
  weights_ok = w_task.size() == 0 || (w_task.minCoeff() >= 0.0 && std::isfinite(w_task.sum()));
  auto& Cx = C_x;
  Cx.setZero();
  auto& lx = l_x;
  auto& ux = u_x;
  for (size_t i = 0; i < contacts.size(); ++i) {
    Contact& c = *contacts[i];
    const int r = contact_row[i], in = contact_in[i];
    c.motion_rows(state, tick, Jc.middleRows(r, c.dim), rc.segment(r, c.dim));
    Eigen::MatrixXd& Cl = C_contact_[i];
    Cl.setZero();
    c.force_bounds(tick, Cl, lx.segment(in, c.n_in), ux.segment(in, c.n_in));
    Cx.block(in, layout.forces() + r, c.n_in, c.dim) = Cl;
    if (c.active)
      c.force_jacobian(state, tick, Jc.middleRows(r, c.dim), Jf.middleRows(r, c.dim));
    else
      Jf.middleRows(r, c.dim).setZero();
  }
  for (size_t i = 0; i < constraints.size(); ++i) {
    Constraint& con = *constraints[i];
    const int in = constraint_in[i];
    con.fill(state, tick, Cx.middleRows(in, con.n_in), lx.segment(in, con.n_in), ux.segment(in, con.n_in));
  }
  if (!weights_ok) return false;
  const int n_u = nv - na, ta = layout.tau();
  if (eliminate_torques) {  // P = [M_a  −J_f,aᵀ] into T, h_a into t₀ (x = T y + t₀)
    T.block(nv, 0, na, nv) = state.M.bottomRows(na);
    T.block(nv, nv, na, nf) = -Jf.rightCols(na).transpose();
    t0.segment(nv, na) = state.h.tail(na);
  }
  // the cost: H = 2 Σ w aᵀa + 2ε I over x (Tᵀ(·)T when eliminated), g = −2 Σ w b a, row by row
  H.setZero();
  g.setZero();
  for (size_t i = 0; i < tasks.size(); ++i)
    if (tasks[i]->dim > 0 && tasks[i]->weight != 0.0) add_task(i);
  if (regularization != 0.0) {
    if (!eliminate_torques) {
      H.diagonal().array() += 2.0 * regularization;
    } else {  // ε‖q̈‖² + ε‖λ‖² + ε‖P y + h_a‖²
      H.diagonal().array() += 2.0 * regularization;
      const auto P = T.middleRows(nv, na);
      for (int j = 0; j < na; ++j) {
        row_ = P.row(j).transpose();
        add_row(2.0 * regularization, -t0[nv + j], 0, n - 1);
      }
    }
  }
  H.triangularView<Eigen::StrictlyLower>() = H.transpose();  // add_row wrote the upper triangle
  if (!eliminate_torques) {
    A.topLeftCorner(nv, nv) = state.M;
    A.block(0, layout.forces(), nv, nf) = -Jf.transpose();
    b.head(nv) = -state.h;
    contact_equalities(nv, nv + na);
    return true;
  }
  // C = C_x T = C_e + C_τ P, the bounds shifted by C_τ h_a, on the nonzero entries of C_τ
  const auto P = T.middleRows(nv, na);
  C.leftCols(nv) = C_x.leftCols(nv);
  C.rightCols(nf) = C_x.rightCols(nf);
  l = l_x;
  u = u_x;
  for (int j = 0; j < na; ++j) {
    const double* column = C_x.col(ta + j).data();
    const double h_j = t0[nv + j];
    for (int i = 0; i < n_in; ++i) {
      const double c = column[i];
      if (c == 0.0) continue;
      C.row(i).noalias() += c * P.row(j);
      l[i] -= c * h_j;
      u[i] -= c * h_j;
    }
  }
  if (n_u) {
    A.topLeftCorner(n_u, nv) = state.M.topRows(n_u);
    A.block(0, nv, n_u, nf) = -Jf.leftCols(n_u).transpose();
    b.head(n_u) = -state.h.head(n_u);
  }
  contact_equalities(n_u, nv);
  return true;
}

void Formulation::add_task(size_t i) {
  const Task& t = *tasks[i];
  const int nv = layout.nv, na = layout.na, ta = layout.tau();
  const int c0 = t.col_start, k = t.col_count < 0 ? nx - c0 : t.col_count, r0 = task_row[i];
  const double w2 = 2.0 * t.weight;
  // the solver column of x column c: itself, or c − na for λ when τ is eliminated (τ columns go through P)
  const bool through_P = eliminate_torques && c0 < ta + na && c0 + k > ta;
  const int shift = eliminate_torques && c0 >= ta + na ? -na : 0;
  for (int r = r0; r < r0 + t.dim; ++r) {
    double b_r = b_task[r];
    int lo = n, hi = -1;
    if (!through_P) {
      for (int c = c0; c < c0 + k; ++c) {
        const double a = A_task(r, c);
        if (a == 0.0) continue;
        const int s = c + shift;
        row_[s] = a;
        lo = std::min(lo, s);
        hi = s;
      }
    } else {
      const auto P = T.middleRows(nv, na);
      for (int c = c0; c < c0 + k; ++c) {
        const double a = A_task(r, c);
        if (a == 0.0) continue;
        if (c < ta) {
          row_[c] += a;
          lo = std::min(lo, c);
          hi = std::max(hi, c);
        } else if (c >= ta + na) {
          row_[c - na] += a;
          lo = std::min(lo, c - na);
          hi = std::max(hi, c - na);
        } else {  // a τ_j entry: a P.row(j), and b − a h_j
          row_.noalias() += a * P.row(c - ta).transpose();
          b_r -= a * t0[c];
          lo = 0;
          hi = n - 1;
        }
      }
    }
    if (hi >= 0) add_row(w2, b_r, lo, hi);
  }
}

void Formulation::add_row(double w2, double b_r, int lo, int hi) {
  int first = hi + 1, last = lo - 1, nnz = 0;
  for (int c = lo; c <= hi; ++c)
    if (row_[c] != 0.0) {
      first = std::min(first, c);
      last = c;
      ++nnz;
    }
  if (nnz == 0) return;
  const int span = last - first + 1;
  if (2 * nnz >= span) {  // dense enough: the upper triangle of one outer product on the span
    const double* a = row_.data() + first;
    for (int j = 0; j < span; ++j) {
      const double wa = w2 * a[j];
      if (wa == 0.0) continue;
      double* column = &H(first, first + j);
      for (int i = 0; i <= j; ++i) column[i] += wa * a[i];
      g[first + j] -= wa * b_r;
    }
  } else {  // sparse: the nonzero pairs of the upper triangle only
    nz_.clear();
    for (int c = first; c <= last; ++c)
      if (row_[c] != 0.0) nz_.push_back(c);
    for (int p = 0; p < nnz; ++p) {
      const int cp = nz_[p];
      const double wa = w2 * row_[cp];
      double* column = &H(0, cp);
      for (int q = 0; q <= p; ++q) column[nz_[q]] += wa * row_[nz_[q]];
      g[cp] -= wa * b_r;
    }
  }
  row_.segment(first, span).setZero();
}

void Formulation::contact_equalities(int row0, int force_col0) {
  for (size_t i = 0; i < contacts.size(); ++i) {
    const Contact& c = *contacts[i];
    const int r = contact_row[i];
    auto rows = A.middleRows(row0 + r, c.dim);
    rows.setZero();
    if (c.active) {
      rows.leftCols(layout.nv) = Jc.middleRows(r, c.dim);
      b.segment(row0 + r, c.dim) = rc.segment(r, c.dim);
    } else {
      rows.block(0, force_col0 + r, c.dim, c.dim).setIdentity();
      b.segment(row0 + r, c.dim).setZero();
    }
  }
}

void Formulation::full_solution(const Eigen::VectorXd& solution, Eigen::Ref<Eigen::VectorXd> x) const {
  if (!eliminate_torques) {
    x = solution;
    return;
  }
  const int nv = layout.nv, na = layout.na, nf = layout.nf;
  x.head(nv) = solution.head(nv);
  x.segment(nv, na).noalias() = T.middleRows(nv, na) * solution;
  x.segment(nv, na) += t0.segment(nv, na);
  x.tail(nf) = solution.tail(nf);
}

}  // namespace wbc
