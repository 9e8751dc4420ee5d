// SPDX-License-Identifier: MIT
#pragma once

/// ipend: exact equations of motion M(q) q̈ + h(q, q̇) = Q of a cart carrying n pendulum links.
/// Everything but the simulation (ipend/simulate.hpp) and model files (ipend/json.hpp).

#include "check.hpp"
#include "closed_form.hpp"
#include "conditioning.hpp"
#include "crba.hpp"
#include "description.hpp"
#include "forward_dynamics.hpp"
#include "derivatives.hpp"
#include "kinematics.hpp"
#include "lagrangian_form.hpp"
#include "model.hpp"
#include "rnea.hpp"
#include "spatial.hpp"
