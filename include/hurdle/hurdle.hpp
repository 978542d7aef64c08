// SPDX-License-Identifier: MIT
/// @file
/// Umbrella header: every public hurdle header.
#pragma once

#include "hurdle/config.hpp"
#include "hurdle/types.hpp"
#include "hurdle/cpg/concept.hpp"
#include "hurdle/learn/concept.hpp"
#include "hurdle/novelty/concept.hpp"
#include "hurdle/predict/concept.hpp"
#include "hurdle/predict/rate_concept.hpp"
#include "hurdle/predict/lms.hpp"
#include "hurdle/predict/nlms.hpp"
#include "hurdle/predict/newton.hpp"
#include "hurdle/predict/rls.hpp"
#include "hurdle/predict/rate.hpp"
#include "hurdle/novelty/gain_params.hpp"
#include "hurdle/novelty/gaussian_gain.hpp"
#include "hurdle/novelty/confidence_gain.hpp"
#include "hurdle/detection.hpp"
#include "hurdle/raw/stride_divider.hpp"
#include "hurdle/controller.hpp"
#include "hurdle/cpg/gait.hpp"
#include "hurdle/cpg/hopf_network.hpp"
#include "hurdle/cpg/hopf_cpg.hpp"
#include "hurdle/cpg/reflex.hpp"
#include "hurdle/learn/stm_map.hpp"
#include "hurdle/io/state_file.hpp"
