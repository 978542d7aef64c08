// SPDX-License-Identifier: MIT
/// @file
/// The naive baseline: the detection stage's maths written the straightforward way,
/// one object per (sensor, phase) cell with its own dynamic-size vectors, its own
/// inverse Hessian (Newton, RLS), its own rate and gain object.
///
/// It does the same arithmetic as hurdle's DetectionStage (checked against it in
/// support/main.cpp before any benchmark runs): same calibration of the LMS
/// rate, same forgetting and cycling regulariser of P, same confidence
/// schedule and gain rules. What it does differently is the layout: each cell
/// updates its own copy of everything that hurdle shares per phase (P_j u,
/// the Sherman-Morrison update of P_j, the experience curve), with Eigen
/// dynamic vectors and matrices (or std::vector) per cell. Nothing is
/// allocated per update.
#pragma once

#include <hurdle/predict/detail/power_iteration.hpp>
#include <hurdle/predict/detail/symmetric.hpp>
#include <hurdle/detection.hpp>
#include <hurdle/novelty/confidence_gain.hpp>
#include <hurdle/novelty/gaussian_gain.hpp>
#include <hurdle/predict/lms.hpp>
#include <hurdle/predict/newton.hpp>
#include <hurdle/predict/nlms.hpp>
#include <hurdle/predict/rate.hpp>
#include <hurdle/predict/rls.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

namespace hurdle_bench::naive {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using hurdle::ConstVectorView;
using hurdle::GridShape;
using hurdle::Index;
using hurdle::Scalar;

// ---- predictors, one per cell ------------------------------------------------

class LmsCell {
 public:
  LmsCell(Index n, const hurdle::Lms::Params& p)
      : p_(p), w_(VectorXd::Zero(n)), corr_(MatrixXd::Zero(n, n)), va_(n), vb_(n), eta_(p.fixed_rate) {}
  void observe(ConstVectorView u) {
    if (p_.fixed_rate > 0.0 || calibrated_ >= p_.calibration_samples) return;
    corr_ += u * u.transpose();
    ++calibrated_;
    const Scalar lmax = hurdle::detail::largest_eigenvalue(corr_, va_, vb_) / static_cast<Scalar>(calibrated_);
    eta_ = lmax > 0.0 ? 1.0 / (p_.rate_divisor * lmax) : 0.0;
  }
  Scalar predict(ConstVectorView u) const { return w_.dot(u); }
  void learn(ConstVectorView u, Scalar d, Scalar mu, Scalar /*phase_mean_mu*/) { w_ += (mu * d) * u; }
  Scalar max_rate() const { return eta_; }

 private:
  hurdle::Lms::Params p_;
  VectorXd w_;
  MatrixXd corr_;
  VectorXd va_, vb_;
  Index calibrated_ = 0;
  Scalar eta_;
};

class NlmsCell {
 public:
  NlmsCell(Index n, const hurdle::Nlms::Params& p) : p_(p), w_(n, 0.0) {}
  void observe(ConstVectorView) {}
  Scalar predict(ConstVectorView u) const {
    Scalar h = 0;
    for (std::size_t k = 0; k < w_.size(); ++k) h += w_[k] * u(static_cast<Index>(k));
    return h;
  }
  void learn(ConstVectorView u, Scalar d, Scalar mu, Scalar) {
    Scalar norm2 = 0;
    for (Index k = 0; k < u.size(); ++k) norm2 += u(k) * u(k);
    const Scalar step = mu * d / (p_.epsilon + norm2);
    for (std::size_t k = 0; k < w_.size(); ++k) w_[k] += step * u(static_cast<Index>(k));
  }
  Scalar max_rate() const { return p_.step; }

 private:
  hurdle::Nlms::Params p_;
  std::vector<Scalar> w_;
};

/// P <- (P - g g^T / (lambda + u^T g)) / lambda with g = P u, then the
/// cycling regulariser P <- P - rho c c^T / (1 + rho c_k), c = P e_k, on
/// this cell's own full n x n P. The textbook full-matrix form
/// (P -= g g^T / denom; P /= lambda, no symmetry kept) reached inf within
/// 300 updates per cell at lambda = 0.5 in the startup check of
/// support/main.cpp (first version of this file), so the naive cell uses Eigen's symmetric rank update on the upper
/// triangle, as hurdle does: the baseline differs in layout, not in maths.
inline void naive_forget_and_add(MatrixXd& p, VectorXd& g, ConstVectorView u, Scalar lambda) {
  g.noalias() = p.selfadjointView<Eigen::Upper>() * u;
  const Scalar denom = lambda + u.dot(g);
  p.selfadjointView<Eigen::Upper>().rankUpdate(g, -1.0 / denom);
  if (lambda != 1.0) p.triangularView<Eigen::Upper>() *= 1.0 / lambda;
}
inline void naive_regularise(MatrixXd& p, VectorXd& c, Scalar rho, Index k) {
  if (rho <= 0.0) return;
  for (Index i = 0; i < p.rows(); ++i) c(i) = i <= k ? p(i, k) : p(k, i);
  p.selfadjointView<Eigen::Upper>().rankUpdate(c, -rho / (1.0 + rho * c(k)));
}

class NewtonCell {
 public:
  NewtonCell(Index n, const hurdle::Newton::Params& p)
      : p_(p), w_(VectorXd::Zero(n)), inv_(MatrixXd::Identity(n, n) * p.initial_inverse), g_(n), c_(n), k_(n) {}
  void observe(ConstVectorView u) {
    const Index n = w_.size();
    // The regulariser size of hurdle::Newton (detail::regulariser_size).
    const Scalar rho = hurdle::detail::regulariser_size(p_.regularization, p_.forgetting, n);
    naive_forget_and_add(inv_, g_, u, p_.forgetting);
    naive_regularise(inv_, c_, rho, updates_ % n);
    ++updates_;
  }
  Scalar predict(ConstVectorView u) const { return w_.dot(u); }
  void learn(ConstVectorView u, Scalar d, Scalar mu, Scalar) {
    k_.noalias() = inv_.selfadjointView<Eigen::Upper>() * u;
    w_ += (mu * d) * k_;
  }
  Scalar max_rate() const { return p_.max_rate; }

 private:
  hurdle::Newton::Params p_;
  VectorXd w_;
  MatrixXd inv_;
  VectorXd g_, c_, k_;
  Index updates_ = 0;
};

class RlsCell {
 public:
  RlsCell(Index n, const hurdle::Rls::Params& p)
      : p_(p), w_(VectorXd::Zero(n)), inv_(MatrixXd::Identity(n, n) * p.initial_inverse), g_(n), c_(n) {}
  void observe(ConstVectorView) {}
  Scalar predict(ConstVectorView u) const { return w_.dot(u); }
  /// The forgetting follows the phase's mean rate (hurdle::Rls), passed in by the stage.
  void learn(ConstVectorView u, Scalar d, Scalar, Scalar phase_mean_mu) {
    const Index n = w_.size();
    const Scalar lambda = 1.0 - (1.0 - p_.min_forgetting) * std::clamp(phase_mean_mu, 0.0, 1.0);
    naive_forget_and_add(inv_, g_, u, lambda);  // g_ = P_old u
    g_ /= lambda + u.dot(g_);                    // k = P_new u (as hurdle::Rls)
    w_ += d * g_;
    const Scalar rho = hurdle::detail::regulariser_size(p_.regularization, lambda, n);
    naive_regularise(inv_, c_, rho, updates_ % n);
    ++updates_;
  }
  Scalar max_rate() const { return 1.0; }

 private:
  hurdle::Rls::Params p_;
  VectorXd w_;
  MatrixXd inv_;
  VectorXd g_, c_;
  Index updates_ = 0;
};

// ---- rate schedules, one per cell ---------------------------------------------

class ConstantRateCell {
 public:
  explicit ConstantRateCell(const hurdle::ConstantRate::Params& p) : p_(p) {}
  Scalar update(Scalar /*d*/, Scalar eta) { return p_.scale * eta; }
  Scalar confidence() const { return 0.0; }

 private:
  hurdle::ConstantRate::Params p_;
};

class ConfidenceRateCell {
 public:
  explicit ConfidenceRateCell(const hurdle::ConfidenceRate::Params& p)
      : p_(p), recent_(static_cast<std::size_t>(p.window), 0.0) {}
  Scalar update(Scalar d, Scalar eta) {
    const Scalar mu = eta * (1.0 - beta_);
    const auto window = static_cast<Index>(recent_.size());
    recent_[static_cast<std::size_t>(n_ % window)] = std::abs(d);
    const Index filled = std::min(n_ + 1, window);
    Scalar sum = 0;
    for (Index k = 0; k < filled; ++k) sum += recent_[static_cast<std::size_t>(k)];
    const Scalar e = std::min(sum / static_cast<Scalar>(filled), 1.0);
    ++n_;
    const Scalar eps = hurdle::experience(static_cast<Scalar>(n_));
    beta_ = p_.alpha1 * (1.0 - e) * (1.0 - e) * beta_ + p_.alpha2 * eps;
    return mu;
  }
  Scalar confidence() const { return beta_; }

 private:
  hurdle::ConfidenceRate::Params p_;
  std::vector<Scalar> recent_;
  Index n_ = 0;
  Scalar beta_ = 0.0;
};

// ---- gain rules, one per cell ---------------------------------------------------

class GaussianGainCell {
 public:
  explicit GaussianGainCell(const hurdle::GaussianGain::Params& p) : p_(p), g_(p.bounds.initial_gain) {}
  Scalar gain() const { return g_; }
  void update(Scalar d, Scalar /*beta*/) {
    const Scalar z = d - p_.mean;
    const Scalar f = std::exp(-z * z / (2.0 * p_.sigma * p_.sigma)) - 0.5;
    g_ = std::clamp(g_ * (1.0 + p_.bounds.rate * f), p_.bounds.min_gain, p_.bounds.max_gain);
  }

 private:
  hurdle::GaussianGain::Params p_;
  Scalar g_;
};

class ConfidenceGainCell {
 public:
  explicit ConfidenceGainCell(const hurdle::ConfidenceGain::Params& p) : p_(p), g_(p.bounds.initial_gain) {}
  Scalar gain() const { return g_; }
  void update(Scalar, Scalar beta) {
    g_ = std::clamp(g_ * (1.0 + p_.bounds.rate * (beta - 0.5)), p_.bounds.min_gain, p_.bounds.max_gain);
  }

 private:
  hurdle::ConfidenceGain::Params p_;
  Scalar g_;
};

// ---- mapping hurdle policy -> naive cell ------------------------------------------

template <class T>
struct CellOf;
template <>
struct CellOf<hurdle::Lms> {
  using type = LmsCell;
};
template <>
struct CellOf<hurdle::Nlms> {
  using type = NlmsCell;
};
template <>
struct CellOf<hurdle::Newton> {
  using type = NewtonCell;
};
template <>
struct CellOf<hurdle::Rls> {
  using type = RlsCell;
};
template <>
struct CellOf<hurdle::ConstantRate> {
  using type = ConstantRateCell;
};
template <>
struct CellOf<hurdle::ConfidenceRate> {
  using type = ConfidenceRateCell;
};
template <>
struct CellOf<hurdle::GaussianGain> {
  using type = GaussianGainCell;
};
template <>
struct CellOf<hurdle::ConfidenceGain> {
  using type = ConfidenceGainCell;
};

/// The per-cell stage, same interface and Params as hurdle::DetectionStage.
template <class PredictorT, class RateT, class GainT>
class Stage {
 public:
  using Params = typename hurdle::DetectionStage<PredictorT, RateT, GainT>::Params;

  struct Cell {
    typename CellOf<PredictorT>::type predictor;
    typename CellOf<RateT>::type rate;
    typename CellOf<GainT>::type gain;
    Scalar h = 0, d = 0, mu = 0, o = 0;
    Index iterations = 0;
  };

  Stage(const GridShape& shape, const Params& params) : shape_(shape), params_(params) {
    cells_.reserve(static_cast<std::size_t>(shape.cells()));
    for (Index c = 0; c < shape.cells(); ++c) {
      cells_.push_back(Cell{typename CellOf<PredictorT>::type(shape.inputs(), params.predictor),
                            typename CellOf<RateT>::type(params.rate), typename CellOf<GainT>::type(params.gain)});
    }
  }

  [[nodiscard]] hurdle::DetectionStatus update(Index j, ConstVectorView u, ConstVectorView y) {
    if (j < 0 || j >= shape_.phases) return hurdle::DetectionStatus::bad_phase;
    if (!u.allFinite() || !y.allFinite()) return hurdle::DetectionStatus::rejected_sample;
    const Index ns = shape_.sensors;
    Scalar mu_sum = 0;
    for (Index i = 0; i < ns; ++i) {
      Cell& c = cells_[static_cast<std::size_t>(j * ns + i)];
      c.predictor.observe(u);
      c.h = c.predictor.predict(u);
      c.d = y(i) - c.h;
      c.mu = c.rate.update(c.d, c.predictor.max_rate());
      mu_sum += c.mu;
    }
    const Scalar mu_mean = mu_sum / static_cast<Scalar>(ns);
    for (Index i = 0; i < ns; ++i) {
      Cell& c = cells_[static_cast<std::size_t>(j * ns + i)];
      c.predictor.learn(u, c.d, c.mu, mu_mean);
      const bool warm = c.iterations >= params_.warmup_iterations;
      const Scalar scaled = c.gain.gain() * c.d;
      const bool signed_ok = params_.polarity == hurdle::Polarity::both || scaled < 0.0;
      c.o = warm && signed_ok && std::abs(scaled) > params_.threshold ? scaled : 0.0;
      c.gain.update(c.d, c.rate.confidence());
      ++c.iterations;
    }
    return hurdle::DetectionStatus::ok;
  }

  const Cell& cell(Index i, Index j) const { return cells_[static_cast<std::size_t>(shape_.cell(i, j))]; }

 private:
  GridShape shape_;
  Params params_;
  std::vector<Cell> cells_;
};

}  // namespace hurdle_bench::naive
