// SPDX-License-Identifier: MIT
// The double instantiations of ipend/control/linearize.hpp (see control_instances.cpp): a file of their
// own, so that the two halves of ipend_control_instances compile on two cores at once.
#include <ipend/control/linearize.hpp>

namespace ipend {
IPEND_LINEARIZE_INSTANCES(template)
}  // namespace ipend
