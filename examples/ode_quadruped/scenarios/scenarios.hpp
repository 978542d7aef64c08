// SPDX-License-Identifier: MIT
/// @file
/// The experiments' entry points, one file each, registered in scenario.cpp.
#pragma once

#include <cstdio>
#include <iosfwd>
#include <string>

#include "quadruped/scenario.hpp"

namespace quadruped {

/// Each experiment of chapter 5 (and two checks of the set-up) runs on the
/// Options run_scenario hands it, writes its table to `out` and progress to
/// `err`, and judges itself in Outcome::verdict.
Outcome run_walk(const Options& o, std::ostream& out, std::ostream& err);          ///< walk.cpp
Outcome run_learn_fixed(const Options& o, std::ostream& out, std::ostream& err);   ///< learn_fixed.cpp
Outcome run_reflex_sweep(const Options& o, std::ostream& out, std::ostream& err);  ///< reflex_sweep.cpp
Outcome run_detect(const Options& o, std::ostream& out, std::ostream& err);        ///< detect.cpp
Outcome run_gait_switch(const Options& o, std::ostream& out, std::ostream& err);   ///< gait_switch.cpp
Outcome run_noise(const Options& o, std::ostream& out, std::ostream& err);         ///< noise.cpp
Outcome run_learn_two(const Options& o, std::ostream& out, std::ostream& err);     ///< learn_two.cpp
Outcome run_learn_shift(const Options& o, std::ostream& out, std::ostream& err);   ///< learn_shift.cpp
Outcome run_learn_many(const Options& o, std::ostream& out, std::ostream& err);    ///< learn_many.cpp

/// `v` printed with the printf format `f` (one double), for tables and verdicts.
inline std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

}  // namespace quadruped
