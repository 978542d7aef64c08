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
#include "hurdle/raw/stride_divider.hpp"
