// SPDX-License-Identifier: MIT
#pragma once

/// ipend: exact equations of motion M(q) q̈ + h(q, q̇) = Q of a cart carrying n pendulum links.
/// Everything but the simulation (ipend/integration/simulate.hpp) and model files (ipend/io/json.hpp).

#include "ipend/core/check.hpp"
#include "ipend/algorithm/closed_form.hpp"
#include "ipend/algorithm/conditioning.hpp"
#include "ipend/algorithm/crba.hpp"
#include "ipend/model/description.hpp"
#include "ipend/algorithm/forward_dynamics.hpp"
#include "ipend/algorithm/derivatives.hpp"
#include "ipend/model/kinematics.hpp"
#include "ipend/algorithm/lagrangian_form.hpp"
#include "ipend/model/model.hpp"
#include "ipend/algorithm/regressor.hpp"
#include "ipend/algorithm/rnea.hpp"
#include "ipend/core/spatial.hpp"
#include "ipend/core/trig.hpp"
