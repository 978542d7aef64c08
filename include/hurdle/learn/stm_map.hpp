// SPDX-License-Identifier: MIT
/// @file
/// The dissertation's short-term-memory learning map: activation and STM cells, the learned weight map and the output bl.
#pragma once

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>

#include "hurdle/detail/finite.hpp"
#include "hurdle/learn/concept.hpp"
#include "hurdle/params.hpp"
#include "hurdle/state_rule.hpp"
#include "hurdle/types.hpp"

namespace hurdle {

/// Which memories the map's output bl follows (StmMap::Params::readout).
///   phase:  s_j of Eq. 3.29, phase j's n_s cells while the stride is in
///           phase j: a detection acts at its own phase, one stride later.
///   stride: s = sum_j s_j, every phase's cells at every tick: a detection
///           acts from the tick it is made, over the whole stride (a
///           departure from Eq. 3.29, docs/learning.md §16).
enum class Readout { phase, stride };

/// Which sign a learning signal applies with (StmMap::Params::signal_sign).
///   touch:    its own delta, Eq. 3.28.
///   response: the sign of the present response sum_ij w_ij |x_stm_ij|
///             where that is not 0 (else delta): every touch grows the
///             response the map has, whichever side was touched (a
///             departure from Eq. 3.28, docs/learning.md §16).
enum class SignalSign { touch, response };

/// How a learning signal changes the weights (StmMap::Params::weight_update).
///   dissertation: Eqs. 3.27-3.28, dw_ij = delta g x_stm_ij (|w_ij| + c)
///                 alpha_stm, then each phase's norm into [min_weight_norm,
///                 max_weight_norm]. A signal's effect on the response is
///                 set by |w| and the norm, not by what the signal asks.
///   projection:   the response of the memory present, r = w . |x_stm| / k
///                 (k = n_p under Readout::phase, the stride's mean of s_j;
///                 1 under Readout::stride), is moved by delta g
///                 response_step along |x_stm| (a normalised-LMS step), but
///                 never beyond +-max_response in delta's direction; then each
///                 phase's norm <= max_weight_norm. Cells a pattern does not
///                 share keep their weights, a pattern's learned change grows
///                 with its signals until they stop, and a signal that asks
///                 for more of a saturated change changes nothing (a
///                 departure from Eq. 3.28, docs/learning.md §26).
enum class WeightUpdate { dissertation, projection };

/// Short-term-memory learning map (dissertation section 3.2, Eqs. 3.24-3.30;
/// docs/equations.md). Models hurdle::LearningMap.
///
/// One activation cell x_act, one STM cell x_stm and one weight w per
/// (sensor i, phase j) cell, stored phase-major (GridShape::cell), so the n_s
/// cells of a phase are one contiguous block:
///   tau_act  dx_act/dt = -x_act + o                            (3.24)
///   tau_stm  dx_stm/dt = -x_stm + x_act                        (3.25)
///   tau_stm = T_s (r + (D - r) / (1 + e^{k (x_act - x_stm)}))   (3.26)
///   dw_ij = delta g x_stm_ij (|w_ij| + c) alpha_stm, then ||w_j|| = 1  (3.27-3.28)
///   s_j = sum_i w_ij |x_stm_ij|                                (3.29)
///   tau_bl  dbl/dt = -bl + s_j                                 (3.30)
/// (under Readout::stride, s_j in 3.30 is replaced by sum_j s_j; the
/// strength g of a signal is 1 in the dissertation, docs/learning.md §17;
/// under WeightUpdate::projection a signal moves the present memory's
/// response instead of taking the step of 3.28, docs/learning.md §26).
/// With the defaults T_s = 1 s, r = 1, D = 3, k = 100 this is (3.26) as
/// printed: tau_stm runs from 1 s while the activation is above the memory
/// to 3 s while it is below, so an approach's pattern is kept for the one
/// or two strides until the paw meets the obstacle (docs/equations.md
/// works the numbers out; the defaults of the constants the dissertation
/// leaves open are argued there too).
///
/// Integration, every controller tick: every cell is advanced (every memory
/// must decay), each linear equation by its exact step for an input held
/// over the tick, x <- u + (x - u) e^{-dt/tau}, with tau_stm frozen at its
/// value for the new activation and the old memory (a first-order
/// splitting: dt / tau_stm <= 0.005 at controller rates). Every step
/// multiplies a distance to its target by a factor in (0, 1), so it is
/// stable for any dt > 0 and never overshoots. A cell at rest (o, x_act,
/// x_stm all 0) is a fixed point and is skipped; values below
/// `memory_floor` are zeroed so that cells do come to rest.
///
/// Real time: the constructor allocates everything; set_novelty, integrate
/// and learn never allocate and never throw.
class StmMap {
 public:
  static constexpr const char* name = "StmMap";

  /// The dissertation gives no values for tau_act, tau_bl, alpha_stm, c or
  /// the cool-down; the defaults are ours (docs/equations.md): tau_act of
  /// two 25 ms phases, so the activation follows its held input well within
  /// a stride; tau_bl of 0.2 s, smoothing bl over a few phases so the CPG
  /// amplitude does not step; c = 0.1 and alpha_stm = 5, a few encounters to
  /// learn (the dissertation's robot needed about 5); a 1 s cool-down, about
  /// one stride.
  struct Params {
    Scalar tau_act = 0.05;
    Scalar tau_bl = 0.2;
    Scalar stm_time_scale = 1.0;
    Scalar stm_tau_rise = 1.0;
    Scalar stm_tau_decay = 3.0;
    Scalar stm_steepness = 100.0;
    /// STM values of an approach are small (~0.05), and after the first
    /// signal each phase's weights are already unit-norm, so a correction
    /// changes w by about delta x_stm alpha_stm relative to |w|: 5 makes the
    /// second and later signals count (tests/test_controller.cpp's closed
    /// loop learns every start distance in <= 4 signals with 5; with 0.5
    /// some take > 20).
    Scalar alpha_stm = 5.0;
    Scalar c = 0.1;
    /// Both norms 1 is the dissertation's ||w_j|| = 1: a signal can only
    /// re-orient w_j, so |s_j| <= ||x_stm_j|| however often a pattern fails.
    /// A larger max lets repeated same-sign signals on a pattern also grow
    /// its response (each by about a factor 1 + alpha_stm x_stm), up to the
    /// cap; the floor keeps the first signal's one-shot effect.
    Scalar min_weight_norm = 1.0;
    Scalar max_weight_norm = 1.0;
    Scalar cooldown = 1.0;
    /// At the default a memory of 1 comes to rest after 46 s of decay
    /// (tau_stm = 3 s while the memory is large, tending to 2 s as it nears
    /// the activation 0).
    Scalar memory_floor = 1e-9;
    Readout readout = Readout::phase;
    SignalSign signal_sign = SignalSign::touch;
    WeightUpdate weight_update = WeightUpdate::dissertation;
    /// WeightUpdate::projection: the change of the response per unit of
    /// signal strength, in units of bl.
    Scalar response_step = 0.01;
    /// WeightUpdate::projection: no signal moves a response beyond +-this
    /// (bl units; the bl at which the stride modulation saturates).
    Scalar max_response = std::numeric_limits<Scalar>::infinity();
    /// WeightUpdate::projection: the step is divided by ||x_stm||^2 +
    /// floor^2, so a faint memory (a few weak detections) gets a smaller
    /// change, not huge weights (unit of o).
    Scalar projection_floor = 0.05;

    template <class P, class V, detail::if_params<P, Params> = 0>
    friend void visit_params(P& p, V&& v) {
      v(ParamInfo{"tau_act", "tau_act", "time constant of the activation cells (3.24)", "s", Bounds::above(0)},
        p.tau_act);
      v(ParamInfo{"tau_bl", "tau_bl", "time constant of the output bl (3.30)", "s", Bounds::above(0)}, p.tau_bl);
      v(ParamInfo{"stm_time_scale", "T_s", "multiplies tau_stm of (3.26)", "s", Bounds::above(0)}, p.stm_time_scale);
      v(ParamInfo{"stm_tau_rise", "r", "tau_stm / T_s while x_act >> x_stm (3.26: 1)", "", Bounds::above(0)},
        p.stm_tau_rise);
      v(ParamInfo{"stm_tau_decay", "D", "tau_stm / T_s while x_act << x_stm (3.26: 3), >= stm_tau_rise", "",
                  Bounds::above(0)},
        p.stm_tau_decay);
      v(ParamInfo{"stm_steepness", "k", "the 100 of d = 100 (x_act - x_stm) in (3.26)", "1 / unit of o",
                  Bounds::above(0)},
        p.stm_steepness);
      v(ParamInfo{"alpha_stm", "alpha_stm", "the rate of a weight update (3.28)", "", Bounds::above(0)}, p.alpha_stm);
      v(ParamInfo{"c", "c", "starts learning from w = 0 (3.28)", "", Bounds::above(0)}, p.c);
      v(ParamInfo{"min_weight_norm", "", "each phase's weights are rescaled to a norm >= this after a signal", "",
                  Bounds::above(0)},
        p.min_weight_norm);
      v(ParamInfo{"max_weight_norm", "", "and <= this, >= min_weight_norm", "", Bounds::above(0)}, p.max_weight_norm);
      v(ParamInfo{"cooldown", "", "time after an accepted signal during which others are ignored", "s",
                  Bounds::at_least(0)},
        p.cooldown);
      v(ParamInfo{"memory_floor", "", "activations and memories below it become 0 (0 keeps every tail)", "unit of o",
                  Bounds::at_least(0)},
        p.memory_floor);
      v(ParamInfo{"readout", "", "bl follows phase j's memories (3.29) or every phase's, summed", "",
                  Bounds::in(0, 1), "phase|stride"},
        p.readout);
      v(ParamInfo{"signal_sign", "", "a signal applies with its delta (3.28) or the present response's sign", "",
                  Bounds::in(0, 1), "touch|response"},
        p.signal_sign);
      v(ParamInfo{"weight_update", "", "a signal updates w by Eq. 3.28 or projects the response by response_step", "",
                  Bounds::in(0, 1), "dissertation|projection"},
        p.weight_update);
      v(ParamInfo{"response_step", "", "projection: the response's change per unit of signal strength", "unit of bl",
                  Bounds::above(0)},
        p.response_step);
      v(ParamInfo{"max_response", "", "projection: no signal moves a response beyond +-this", "unit of bl",
                  Bounds::above(0).or_infinite()},
        p.max_response);
      v(ParamInfo{"projection_floor", "", "projection: the step is divided by ||x_stm||^2 + floor^2", "unit of o",
                  Bounds::at_least(0)},
        p.projection_floor);
    }
  };

  /// @throws ConfigError naming the parameter and its bound.
  StmMap(const GridShape& shape, const Params& params)
      : shape_(checked(shape, params)),
        params_(params),
        held_(Vector::Zero(shape_.cells())),
        act_(Vector::Zero(shape_.cells())),
        stm_(Vector::Zero(shape_.cells())),
        w_(Vector::Zero(shape_.cells())),
        previous_w_(Vector::Zero(shape_.cells())),
        live_(Eigen::Array<Index, Eigen::Dynamic, 1>::Zero(shape_.cells())),
        listed_(Eigen::Array<bool, Eigen::Dynamic, 1>::Constant(shape_.cells(), false)),
        work_(Matrix::Zero(shape_.cells(), 4)) {}

  /// Holds phase j's novelty output as the input o of its n_s activation
  /// cells until phase j's next set_novelty, one stride later (3.24). The
  /// magnitude |o_ij| is taken, so a signed detection may be passed.
  /// @return bad_phase (j outside [0, n_p)), bad_size (o not of size n_s)
  ///         or bad_value (a non-finite value), holding nothing; else ok.
  [[nodiscard]] Status set_novelty(Index j, ConstVectorView o) noexcept {
    if (!detail::valid_phase(shape_, j)) return Status::bad_phase;
    if (o.size() != shape_.sensors) return Status::bad_size;
    if (!detail::all_finite(o)) return Status::bad_value;
    const Index first = j * shape_.sensors;
    held_.segment(first, shape_.sensors) = o.cwiseAbs();
    for (Index c = first; c < first + shape_.sensors; ++c) {
      if (held_(c) != 0 && !listed_(c)) list(c);
    }
    return Status::ok;
  }

  /// Advances every activation and STM cell, then bl towards s_j, by dt
  /// (Eqs. 3.24-3.26, 3.29-3.30), and runs down the learning cool-down.
  /// @param j   the stride phase the robot is in now, [0, n_p)
  /// @param dt  the tick, s, finite > 0
  /// @return bad_phase or bad_dt, changing nothing, for an invalid j or dt;
  ///         else ok. Any finite dt > 0 is one closed-form decay step: no
  ///         loop depends on dt.
  [[nodiscard]] Status integrate(Index j, Scalar dt) noexcept {
    if (!detail::valid_phase(shape_, j)) return Status::bad_phase;
    if (!(dt > 0) || !std::isfinite(dt)) return Status::bad_dt;
    if (dt != cached_dt_) cache_decays(dt);
    const Scalar s = synapse(j);
    step_cells(dt);
    const Scalar next_bl = s + (bl_ - s) * bl_decay_;
    bl_ = std::abs(next_bl) <= kLargest ? next_bl : saturated_blend(s);
    cooldown_left_ = cooldown_left_ > dt ? cooldown_left_ - dt : Scalar(0);
    return Status::ok;
  }

  /// Applies a learning signal (3.27)-(3.28) (under WeightUpdate::projection,
  /// project()'s step instead): w_ij += delta g x_stm_ij
  /// (|w_ij| + c) alpha_stm for every cell, then rescales each phase's
  /// weight vector over its n_s sensors into [min_weight_norm,
  /// max_weight_norm] (by default to unit norm; an all-zero vector is left
  /// at zero), and starts the cool-down. A phase whose update or norm
  /// leaves double's range (a huge alpha_stm or memory) is redone with
  /// scaled terms, so w_j keeps the update's direction and stays finite.
  /// @param delta     +1 "paw placement" (lengthen the stride), -1 "paw
  ///                  extension" (shorten it)
  /// @param strength  g, the signal's size; 1 is Eq. 3.28's. A graded
  ///                  signal (Controller::Params::lift_off_learning) says
  ///                  how far the step-over was from its target; with the
  ///                  unit norm it only turns w_j faster or slower.
  /// @return false, changing nothing, for delta not +-1, a strength not
  ///         finite > 0 (or g alpha_stm beyond double), or during the cool-down of a previous signal (one
  ///         encounter, one signal).
  [[nodiscard]] bool learn(int delta, Scalar strength = 1) noexcept {
    if ((delta != 1 && delta != -1) || cooldown_left_ > 0) return false;
    if (!(strength > 0) || !std::isfinite(strength)) return false;
    if (params_.signal_sign == SignalSign::response) {
      const Scalar response = stride_sum();
      if (response != 0) delta = response > 0 ? 1 : -1;  // NaN keeps delta
    }
    if (params_.weight_update == WeightUpdate::projection) {
      if (!project(delta, strength)) return false;
      cooldown_left_ = params_.cooldown;
      return true;
    }
    const Scalar step = static_cast<Scalar>(delta) * strength * params_.alpha_stm;
    if (!std::isfinite(step)) return false;
    previous_w_ = w_;
    w_.array() += step * stm_.array() * (w_.array().abs() + params_.c);
    for (Index j = 0; j < shape_.phases; ++j) {
      auto wj = w_.segment(j * shape_.sensors, shape_.sensors);
      const Scalar norm = wj.norm();
      // A norm that is not a finite positive number, with a w_j that is not
      // all zero, means that dw or its squares left double's range (a huge
      // alpha_stm or memory, or a tiny one): that phase is redone scaled.
      if (!(norm > 0 && norm <= std::numeric_limits<Scalar>::max()) && !(wj.array() == 0).all()) {
        learn_phase_scaled(j, step);
        continue;
      }
      if (norm > 0 && norm < params_.min_weight_norm) rescale(wj, norm, params_.min_weight_norm);
      if (norm > params_.max_weight_norm) rescale(wj, norm, params_.max_weight_norm);
    }
    cooldown_left_ = params_.cooldown;
    return true;
  }

  /// Clears every activation, memory and held novelty (the pattern of the
  /// approach just passed); weights, bl and the cool-down are kept. For a
  /// controller that knows the obstacle is behind (Controller::Params::
  /// forget_after_reflex), so that its memory does not shape the next one.
  void forget() noexcept {
    for (Index m = 0; m < live_count_; ++m) {
      const Index c = live_(m);
      held_(c) = act_(c) = stm_(c) = 0;
      listed_(c) = false;
    }
    live_count_ = 0;
  }

  /// bl of (3.30): the stride-length change, to be amplified by k_bl.
  Scalar output() const noexcept { return bl_; }
  /// What bl follows while the stride is in phase j, j in [0, n_p): s_j of
  /// (3.29) under Readout::phase, sum_j s_j under Readout::stride; NaN for
  /// a j outside. Saturates at +-DBL_MAX where the sum would overflow.
  Scalar synapse(Index j) const noexcept {
    if (!detail::valid_phase(shape_, j)) return std::numeric_limits<Scalar>::quiet_NaN();
    if (params_.readout == Readout::phase) return phase_synapse(j);
    const Scalar s = stride_sum();
    if (std::abs(s) <= kLargest) return s;
    Scalar sum = 0;  // each partial sum clamped, so never inf - inf
    for (Index k = 0; k < shape_.phases; ++k) sum = std::clamp(sum + phase_synapse(k), -kLargest, kLargest);
    return sum;
  }
  /// s_j of (3.29), phase j's cells only, j in [0, n_p).
  Scalar phase_synapse(Index j) const noexcept {
    if (!detail::valid_phase(shape_, j)) return std::numeric_limits<Scalar>::quiet_NaN();
    const Index n = shape_.sensors;
    const Scalar s = w_.segment(j * n, n).dot(stm_.segment(j * n, n).cwiseAbs());
    return std::abs(s) <= kLargest ? s : saturated_synapse(j);
  }
  /// w per cell (flat cell index); each phase's block is zero or has a norm
  /// in [min_weight_norm, max_weight_norm] (1 by default).
  const Vector& weights() const noexcept { return w_; }
  /// x_act per cell (flat cell index).
  const Vector& activation() const noexcept { return act_; }
  /// x_stm per cell (flat cell index).
  const Vector& memory() const noexcept { return stm_; }
  /// The held novelty magnitudes o per cell (flat cell index).
  const Vector& held_novelty() const noexcept { return held_; }
  /// Seconds of cool-down left before the next learning signal counts.
  Scalar cooldown_left() const noexcept { return cooldown_left_; }
  const GridShape& shape() const noexcept { return shape_; }
  const Params& params() const noexcept { return params_; }

  /// Calls v("name", member) for the whole state: weights, activations,
  /// memories, held novelty, bl and the cool-down timer.
  template <class Visitor>
  void visit_state(Visitor&& v) {
    list_all();  // a visitor may write the cells
    visit_state_impl(*this, v);
  }
  template <class Visitor>
  void visit_state(Visitor&& v) const {
    visit_state_impl(*this, v);
  }

 private:
  template <class Self, class Visitor>
  static void visit_state_impl(Self& self, Visitor& v) {
    v("weights", self.w_);
    v("activation", self.act_, StateRule::non_negative);
    v("memory", self.stm_, StateRule::non_negative);
    v("held_novelty", self.held_, StateRule::non_negative);
    v("bl", self.bl_);
    v("cooldown_left", self.cooldown_left_, StateRule::non_negative);
  }

  /// WeightUpdate::projection's step: r -> r', r = w . m / k, m = |x_stm|,
  ///   r' = r + delta g response_step, kept within max(r, R) above (delta
  ///        > 0) or min(r, -R) below (delta < 0), R = max_response,
  ///   w += (r' - r) k m / (||m||^2 + floor^2),
  /// then each phase's norm clamped to max_weight_norm. false, changing
  /// nothing, where the step or the memory leave double's range.
  bool project(int delta, Scalar strength) noexcept {
    const Scalar asked = static_cast<Scalar>(delta) * strength * params_.response_step;
    const Scalar k = params_.readout == Readout::phase ? static_cast<Scalar>(shape_.phases) : Scalar(1);
    const Scalar q = stm_.squaredNorm() + params_.projection_floor * params_.projection_floor;
    const Scalar r = stride_sum() / k;
    if (!std::isfinite(asked) || !std::isfinite(q) || !std::isfinite(r)) return false;
    const Scalar R = params_.max_response;
    const Scalar target = delta > 0 ? std::min(r + asked, std::max(r, R)) : std::max(r + asked, std::min(r, -R));
    const Scalar factor = (target - r) * k / q;
    if (!(factor != 0) || !std::isfinite(factor)) return true;  // nothing to change: saturated, or no memory
    w_ += factor * stm_.cwiseAbs();
    for (Index j = 0; j < shape_.phases; ++j) {
      auto wj = w_.segment(j * shape_.sensors, shape_.sensors);
      const Scalar norm = wj.norm();
      if (norm > params_.max_weight_norm) rescale(wj, norm, params_.max_weight_norm);
    }
    return true;
  }

  /// sum_j s_j = sum_ij w_ij |x_stm_ij| (3.29 over the stride); may overflow.
  Scalar stride_sum() const noexcept { return w_.dot(stm_.cwiseAbs()); }

  /// |d| beyond which the logistic of (3.26) is 0 or 1 in double: e^{-40} = 4e-18.
  static constexpr Scalar kSaturatedKd = 40;

  /// One tick of every cell not at rest (3.24)-(3.26), each step exact for
  /// its input held over the tick:
  ///   x_act <- o + (x_act - o) e^{-dt/tau_act}
  ///   x_stm <- x_act + (x_stm - x_act) e^{-y},  y = dt / tau_stm of (3.26)
  ///            for the new x_act and the old x_stm.
  /// The logistic of (3.26) comes from E = e^{-d'}, d' = k (x_act - x_stm)
  /// clamped to [-40, 40] (beyond, it is 0 or 1 in double), with (3.26)'s
  /// denominator multiplied out, y = dt (1 + E) / (T_s r (1 + E) + T_s (D -
  /// r) E), so nothing overflows for any steepness or activation. At
  /// controller rates y <= dt / (T_s r) <= 1/64, where e^{-y} is its Taylor
  /// series through y^8 to rounding (the first term left out is below
  /// 1e-22); longer ticks take the exponential. Values whose magnitude falls
  /// below memory_floor become 0.
  ///
  /// A cell at rest (o, x_act and x_stm all 0) is a fixed point of the step.
  /// The cells that are not (listed by set_novelty) are gathered into the
  /// workspace, advanced together and scattered back; those that came to
  /// rest leave the list.
  void step_cells(Scalar dt) noexcept {
    const Index n = live_count_;
    if (n == 0) return;
    const auto cells = live_.head(n);
    auto o = work_.col(0).head(n).array();
    auto act = work_.col(1).head(n).array();
    auto stm = work_.col(2).head(n).array();
    auto e = work_.col(3).head(n).array();
    o = held_(cells).array();
    act = act_(cells).array();
    stm = stm_(cells).array();
    const Scalar rise = params_.stm_time_scale * params_.stm_tau_rise;
    const Scalar span = params_.stm_time_scale * (params_.stm_tau_decay - params_.stm_tau_rise);
    act = o + (act - o) * act_decay_;
    e = detail::exp_of(-(params_.stm_steepness * (act - stm)).max(-kSaturatedKd).min(kSaturatedKd));
    e = dt * (1.0 + e) / (rise * (1.0 + e) + span * e);  // y
    if (dt / rise <= 1.0 / 64) {
      const auto& y = e;
      stm = act + (stm - act) *
                      (1.0 - y * (1.0 - y * (1.0 / 2 - y * (1.0 / 6 - y * (1.0 / 24 - y * (1.0 / 120 - y * (1.0 / 720 - y * (1.0 / 5040 - y * (1.0 / 40320)))))))));
    } else {
      stm = act + (stm - act) * detail::exp_of(-e);
    }
    act = (act.abs() < params_.memory_floor).select(0.0, act);
    stm = (stm.abs() < params_.memory_floor).select(0.0, stm);
    act_(cells) = act.matrix();
    stm_(cells) = stm.matrix();
    Index kept = 0;
    for (Index m = 0; m < n; ++m) {
      if (o(m) != 0 || act(m) != 0 || stm(m) != 0) {
        live_(kept++) = live_(m);
      } else {
        listed_(live_(m)) = false;
      }
    }
    live_count_ = kept;
  }

  void list(Index c) noexcept {
    listed_(c) = true;
    live_(live_count_++) = c;
  }

  void list_all() noexcept {
    live_ = decltype(live_)::LinSpaced(shape_.cells(), 0, shape_.cells() - 1);
    listed_.setConstant(true);
    live_count_ = shape_.cells();
  }

  /// learn()'s update and rescaling of phase j from previous_w_, with every
  /// term carried as a value times 2^E (E the largest exponent among them),
  /// so nothing overflows or underflows to 0; the result is then rescaled
  /// into [min_weight_norm, max_weight_norm] from the scaled norm, or
  /// unscaled when it lies inside (then it is representable).
  void learn_phase_scaled(Index j, Scalar step) noexcept {
    const Index n = shape_.sensors;
    const Index first = j * n;
    // dw_i = step m_i (|w_i| + c) = a' m'_i q'_i 2^{e_t}, with a', m'_i,
    // q'_i scaled by powers of two (exactly) to below 2, 2 and 4: |dw'_i| < 16.
    const Scalar largest_w = previous_w_.segment(first, n).cwiseAbs().maxCoeff();
    const Scalar largest_m = stm_.segment(first, n).cwiseAbs().maxCoeff();
    const int e_a = exponent(step);
    const int e_m = largest_m == 0 ? 0 : exponent(largest_m);
    const int e_q = exponent(std::max(largest_w, params_.c));
    const int e_t = e_a + e_m + e_q;
    const int e = std::max(e_t, exponent(largest_w));
    Scalar* w = w_.data() + first;
    for (Index i = 0; i < n; ++i) {
      const Scalar old = previous_w_[first + i];
      const Scalar q = std::ldexp(std::abs(old), -e_q) + std::ldexp(params_.c, -e_q);
      const Scalar dw = std::ldexp(step, -e_a) * std::ldexp(stm_[first + i], -e_m) * q;
      w[i] = std::ldexp(old, -e) + std::ldexp(dw, e_t - e);
    }
    auto wj = w_.segment(first, n);
    const Scalar scaled_norm = wj.norm();  // |w_i| < 2 + 16: no overflow
    if (!(scaled_norm > 0)) {
      wj.setZero();  // the update cancelled w_j
      return;
    }
    const Scalar norm = std::ldexp(scaled_norm, e);  // may be 0 or inf: compared only
    if (norm < params_.min_weight_norm) {
      rescale(wj, scaled_norm, params_.min_weight_norm);
    } else if (norm > params_.max_weight_norm) {
      rescale(wj, scaled_norm, params_.max_weight_norm);
    } else {
      for (Index i = 0; i < n; ++i) w[i] = std::clamp(std::ldexp(w[i], e), -kLargest, kLargest);
    }
  }

  static constexpr Scalar kLargest = std::numeric_limits<Scalar>::max();

  /// w_j *= target / norm, or, where that factor overflows (a norm far
  /// below a huge min_weight_norm), the unit vector times target.
  template <class Segment>
  static void rescale(Segment&& wj, Scalar norm, Scalar target) noexcept {
    const Scalar factor = target / norm;
    if (factor <= kLargest) {
      wj *= factor;
    } else {
      wj = (wj / norm) * target;
    }
    // A target near DBL_MAX can round a component past it: saturate.
    wj = wj.cwiseMax(-kLargest).cwiseMin(kLargest);
  }

  // ilogb, with 0 below every exponent of a nonzero double.
  static int exponent(Scalar v) noexcept { return v == 0 ? INT_MIN / 4 : std::ilogb(v); }

  /// synapse(j) when the plain sum overflowed: each product w_i |x_stm_i| as
  /// a value below 4 times 2^{e_w + e_m}, summed, then clamped to +-DBL_MAX.
  Scalar saturated_synapse(Index j) const noexcept {
    const Index n = shape_.sensors;
    const Scalar* w = w_.data() + j * n;
    const Scalar* m = stm_.data() + j * n;
    const Scalar largest_w = w_.segment(j * n, n).cwiseAbs().maxCoeff();
    const Scalar largest_m = stm_.segment(j * n, n).cwiseAbs().maxCoeff();
    const int e_w = exponent(largest_w);
    const int e_m = exponent(largest_m);
    Scalar sum = 0;
    for (Index i = 0; i < n; ++i) sum += std::ldexp(w[i], -e_w) * std::ldexp(std::abs(m[i]), -e_m);
    return std::clamp(std::ldexp(sum, e_w + e_m), -kLargest, kLargest);
  }

  /// bl's step towards s when bl - s overflowed (bl and s of opposite signs
  /// near DBL_MAX): the same convex combination, s (1 - e) + bl e, in halves.
  Scalar saturated_blend(Scalar s) const noexcept {
    const Scalar half = 0.5 * s * (1 - bl_decay_) + 0.5 * bl_ * bl_decay_;
    return std::clamp(2 * half, -kLargest, kLargest);
  }

  void cache_decays(Scalar dt) noexcept {
    cached_dt_ = dt;
    act_decay_ = std::exp(-dt / params_.tau_act);
    bl_decay_ = std::exp(-dt / params_.tau_bl);
  }

  // Runs before any member is sized, so a bad configuration throws first.
  static const GridShape& checked(const GridShape& shape, const Params& p) {
    detail::check_shape(shape, name);
    detail::check_params(p, name);
    detail::require(p.stm_tau_decay >= p.stm_tau_rise, name, "stm_tau_decay (D)", ">= stm_tau_rise", p.stm_tau_decay);
    detail::require(p.max_weight_norm >= p.min_weight_norm, name, "max_weight_norm", ">= min_weight_norm",
                    p.max_weight_norm);
    return shape;
  }

  GridShape shape_;
  Params params_;
  Vector held_;  // o, held per cell
  Vector act_;   // x_act
  Vector stm_;   // x_stm
  Vector w_;
  Vector previous_w_;  // learn()'s copy of w before the update (workspace, not state)
  Scalar bl_ = 0;
  Scalar cooldown_left_ = 0;
  // e^{-dt/tau} of the linear cells, recomputed only when dt changes.
  Scalar cached_dt_ = 0;
  Scalar act_decay_ = 1;
  Scalar bl_decay_ = 1;
  // Derived from the cells, not state: the first live_count_ entries of
  // live_ list the cells not at rest (listed_ marks them), which integrate()
  // advances; the workspace holds their o, x_act, x_stm and E side by side.
  Eigen::Array<Index, Eigen::Dynamic, 1> live_;
  Eigen::Array<bool, Eigen::Dynamic, 1> listed_;
  Index live_count_ = 0;
  Matrix work_;
};

static_assert(is_learning_map_v<StmMap>, "StmMap must model hurdle::LearningMap: see hurdle/learn/concept.hpp");

}  // namespace hurdle
