// SPDX-License-Identifier: MIT
// The deprecated names still compile and mean what they did: ipend::Trajectory is RecordedRun,
// Model::absolute_angles() is uses_absolute_angles(). Our own code must not use them (warnings are
// errors), so each use here silences the deprecation warning around that use only.
#include <doctest/doctest.h>

#include <ipend/integration/simulate.hpp>
#include <type_traits>

#include "support.hpp"

namespace {

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"
static_assert(std::is_same_v<ipend::Trajectory, ipend::RecordedRun>);

/// A short run recorded through the deprecated name.
ipend::Trajectory deprecated_run(const ipend::Model<double>& model) {
  ipend::SimulationOptions o;
  o.t_end = 0.1;
  o.dt = 0.05;
  const ipend::Trajectory tr = ipend::simulate(model, Eigen::VectorXd::Zero(2 * model.nv()),
                                               ipend::InputSignal::step(1.0, 0.0), o);
  return tr;
}

/// The deprecated member.
bool deprecated_absolute_angles(const ipend::Model<double>& model) {
  return model.absolute_angles();
}
#pragma GCC diagnostic pop

}  // namespace

TEST_CASE("deprecated names: ipend::Trajectory still names the recorded run") {
  const ipend::Model<double> model(ipend::test::bogdanov());
  const ipend::RecordedRun tr = deprecated_run(model);
  CHECK(tr.size() == 3);
  CHECK(tr.t.back() == 0.1);
}

TEST_CASE("deprecated names: Model::absolute_angles() still says uses_absolute_angles()") {
  for (const ipend::Angles angles : {ipend::Angles::relative, ipend::Angles::absolute}) {
    ipend::Description d = ipend::test::bogdanov();
    d.angles = angles;
    const ipend::Model<double> model(d);
    CHECK(model.uses_absolute_angles() == (angles == ipend::Angles::absolute));
    CHECK(deprecated_absolute_angles(model) == model.uses_absolute_angles());
  }
}
