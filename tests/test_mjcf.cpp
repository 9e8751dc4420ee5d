// SPDX-License-Identifier: MIT
// The MJCF writer: structure of the text, refusals, and (when MuJoCo is installed) agreement of
// MuJoCo's M, bias forces and accelerations with ipend's to 1e-10 relative.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/io/json.hpp>
#include <ipend/io/mjcf.hpp>
#include <sstream>

#include "support.hpp"
#ifdef IPEND_HAVE_MUJOCO
#include "../bench/mujoco_peer.hpp"
#endif

using namespace ipend;
using namespace ipend::test;

namespace {

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t k = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++k;
  return k;
}

}  // namespace

TEST_CASE("mjcf: one slide joint - n hinges - nested bodies - the model's gravity") {
  Description d = chain(3);
  d.gravity = 9.8;
  const std::string xml = to_mjcf(d);
  CHECK(count(xml, "<body ") == 4);
  CHECK(count(xml, "</body>") == 4);
  CHECK(count(xml, "type=\"slide\"") == 1);
  CHECK(count(xml, "type=\"hinge\"") == 3);
  CHECK(count(xml, "<inertial ") == 4);
  CHECK(xml.find("gravity=\"0 0 -9.8\"") != std::string::npos);
  CHECK(xml.find("axis=\"0 1 0\"") != std::string::npos);
  CHECK(xml.find("ref=") == std::string::npos);  // top/cw: MuJoCo's zero is upright already
}

TEST_CASE("mjcf: the frame sets the hinge axis sign and the first joint's reference") {
  Description d = bogdanov();
  d.frame = {Reference::bottom, Direction::ccw};
  const std::string xml = to_mjcf(d);
  CHECK(count(xml, "axis=\"0 -1 0\"") == 2);
  // φ_1 = s (qpos − ref) with s = −1 and qpos = θ_1 = φ_ref + ... ⇒ ref = −s φ_ref = π.
  CHECK(xml.find("ref=\"" + format_number(EIGEN_PI) + "\"") != std::string::npos);
}

TEST_CASE("mjcf: a link and its weight become one body with the combined inertia") {
  // Rod m = 0.75, L = 0.75 (c = 0.375, J = mL²/12) with a 0.25 kg point weight at its end:
  // com = (0.75·0.375 + 0.25·0.75)/1 = 0.46875; J = J_rod + 0.75(0.375−com)² + 0.25(0.75−com)².
  LinkSpec l = rod(0.75, 0.75);
  l.weight.shape = Shape::point;
  l.weight.mass = 0.25;
  const MjcfBody b = mjcf_body(l);
  const double com = 0.46875;
  const double J =
      0.75 * 0.75 * 0.75 / 12 + 0.75 * std::pow(0.375 - com, 2) + 0.25 * std::pow(0.75 - com, 2);
  CHECK(b.mass == doctest::Approx(1.0).epsilon(1e-15));
  CHECK(b.com == doctest::Approx(com).epsilon(1e-15));
  CHECK(b.inertia == doctest::Approx(J).epsilon(1e-14));
}

TEST_CASE("mjcf: models without an MJCF equivalent are refused - naming the field") {
  Description d = chain(2);
  d.simplified = true;
  CHECK_THROWS_WITH_AS(to_mjcf(d), doctest::Contains("simplified:"), InvalidArgument);
  d.simplified = false;
  d.friction = Friction::absolute;
  CHECK_THROWS_WITH_AS(to_mjcf(d), doctest::Contains("friction: absolute joint friction"),
                       InvalidArgument);
  for (LinkSpec& l : d.links) l.damping = 0.0;
  CHECK_NOTHROW(to_mjcf(d));  // no joint damping: absolute and relative friction coincide
  d.links[0].mass = -0.2;
  CHECK_THROWS_WITH_AS(to_mjcf(d), "links[0].mass: must be > 0, got -0.2", InvalidArgument);
}

TEST_CASE("mjcf: ipend export-mjcf writes to_mjcf of the model file and exits 2 on bad input") {
#ifdef IPEND_CLI
  const std::string model = std::string(IPEND_SOURCE_DIR) + "/examples/models/double_sphere.json";
  const std::string out = temp_path("export_mjcf.xml");
  const std::string cmd = std::string(IPEND_CLI) + " export-mjcf " + model + " -o " + out;
  REQUIRE(std::system(cmd.c_str()) == 0);
  std::ifstream in(out);
  std::ostringstream text;
  text << in.rdbuf();
  CHECK(text.str() == to_mjcf(load_model(model)));
  std::filesystem::remove(out);
  const std::string bad = std::string(IPEND_CLI) + " export-mjcf /nonexistent.json 2>/dev/null";
  const int status = std::system(bad.c_str());
  CHECK(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 2);
#else
  skip_test("IPEND_BUILD_CLI is off: no CLI to test");
#endif
}

TEST_CASE("mjcf: MuJoCo's qM qfrc_bias and qacc agree with ipend to 1e-10 (n <= 50)") {
#ifdef IPEND_HAVE_MUJOCO
  std::mt19937 rng(21);
  int k = 0;
  for (int n : {1, 2, 3, 5, 10, 20, 50})
    for (const Frame& f : all_frames()) {
      Description d = chain(n, static_cast<unsigned>(n + k));
      d.frame = f;
      d.angles = (k % 2) ? Angles::relative : Angles::absolute;
      if (k % 3 == 0) {
        WeightSpec& w = d.links.back().weight;
        w.shape = Shape::ring;
        w.mass = 0.2;
        w.inner_radius = 0.03;
        w.outer_radius = 0.05;
        w.position = 0.8 * d.links.back().length;
      }
      ++k;
      const Eigen::VectorXd q = random_vector(n + 1, 3.0, rng), v = random_vector(n + 1, 2.0, rng);
      const double err = peer::agreement(d, q, v, random_vector(1, 3.0, rng)(0));
      INFO("n = " << n << ", frame " << name(f) << ", " << to_string(d.angles) << " angles");
      CHECK(err <= 1e-10);
    }
#else
  skip_test("MuJoCo not found at configure time: the writer's only numeric check");
#endif
}
