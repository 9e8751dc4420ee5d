// SPDX-License-Identifier: MIT
// `ipend linearize`, `ipend equilibria`, `ipend lqr`, `ipend place` and `ipend kalman` run as
// separate processes: output against the library (plumbing), against the single cart-pole's
// closed form and physical laws (independent), and bad input gives exit code 2 with exactly one
// line on stderr.
#include "cli_runner.hpp"
#include "support.hpp"

#ifndef IPEND_CLI

TEST_CASE("cli control: not built") {
  ipend::test::skip_test("IPEND_BUILD_CLI is off: no CLI to test");
}

#else

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ipend/control/equilibria.hpp>
#include <ipend/control/kalman.hpp>
#include <ipend/control/linearize.hpp>
#include <ipend/control/lqr.hpp>
#include <ipend/io/numbers.hpp>
#include <ipend/io/json.hpp>
#include <iterator>
#include <string>

// Everything in a namespace named for the file: the CLI tests compile as unity TUs
// (tests/CMakeLists.txt), where helpers of the same name in two files would clash.
namespace ipend_test_cli_control {

using namespace ipend;
using namespace ipend::test;
using nlohmann::json;

namespace {

std::string model_path(const char* name) {
  return quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/" + name);
}

json parse_output(const Result& r) {
  INFO("stderr: " << r.err);
  REQUIRE(r.code == 0);
  CHECK(r.err.empty());
  REQUIRE(!r.out.empty());
  CHECK(r.out.find('\n') == r.out.size() - 1);
  return json::parse(r.out);
}

void check_error(const std::string& args, const std::string& message) {
  const Result r = ipend_cli(args);
  INFO("ipend " << args);
  INFO("stderr: " << r.err);
  CHECK(r.code == 2);
  CHECK(r.out.empty());
  CHECK(std::count(r.err.begin(), r.err.end(), '\n') == 1);
  CHECK(r.err.rfind("ipend: ", 0) == 0);
  CHECK(r.err.find(message) != std::string::npos);
}

Eigen::MatrixXd matrix_of(const json& j) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(j[0].size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    for (std::size_t k = 0; k < j[i].size(); ++k)
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = j[i][k].get<double>();
  return m;
}

Eigen::VectorXcd complex_of(const json& j) {
  Eigen::VectorXcd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = {j[i][0].get<double>(), j[i][1].get<double>()};
  return v;
}

}  // namespace

TEST_CASE("cli: linearize single.json matches the library and the cart-pole closed form") {
  const json j = parse_output(ipend_cli("linearize " + model_path("single.json")));
  CHECK(j["equilibrium"] == "upright");
  CHECK(j["controllable"] == true);
  const Model<double> model(
      load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/single.json"));
  const Linearization<double> lin = linearize(model, Eigen::Vector2d::Zero().eval());
  CHECK(matrix_of(j["A"]) == lin.A);
  CHECK(matrix_of(j["B"]) == lin.B);
  // docs/MODEL.md §9 single: the closed form of test_linearize (k = cos θ* = 1).
  const double m0 = 0.5, d0 = 0.5, m = 0.2, L = 0.5, d1 = 0.005, g = 9.81, c = L / 2;
  const double Mt = m0 + m, Io = m * L * L / 3, Dl = Mt * Io - m * c * m * c;
  Eigen::Matrix4d A = Eigen::Matrix4d::Zero();
  A(0, 2) = A(1, 3) = 1;
  A(2, 1) = -m * c * m * g * c / Dl;
  A(2, 2) = -Io * d0 / Dl;
  A(2, 3) = m * c * d1 / Dl;
  A(3, 1) = Mt * m * g * c / Dl;
  A(3, 2) = m * c * d0 / Dl;
  A(3, 3) = -Mt * d1 / Dl;
  IPEND_CHECK_CLOSE(matrix_of(j["A"]), A, 1e-12, 1e-12);
  IPEND_CHECK_CLOSE(matrix_of(j["B"]), Eigen::Vector4d(0, 0, Io / Dl, -m * c / Dl), 1e-12, 1e-12);
  // Eigenvalues: λ = 0 (cart) and the roots of the cubic det(λ I − A_reduced) on (θ, ẋ, θ̇).
  const Eigen::VectorXcd l = complex_of(j["eigenvalues"]);
  REQUIRE(l.size() == 4);
  const Eigen::Matrix3d Ar = A.bottomRightCorner(3, 3);
  for (int i = 0; i < 4; ++i) {
    if (std::abs(l(i)) < 1e-9) continue;
    const Eigen::Matrix3cd P =
        l(i) * Eigen::Matrix3cd::Identity() - Ar.cast<std::complex<double> >();
    CHECK(std::abs(P.determinant()) < 1e-9);
  }
  CHECK(l(0).real() > 0);
  CHECK(l(1).real() < 1e-9);
}

TEST_CASE("cli: linearize prints every real as a real - one line and --pretty read back the same types") {
  // The one-line output streams A and B (write_rows), --pretty goes through the JSON library:
  // both must give a JSON reader floats (0.0, not 0), so that they load alike.
  const std::string model = quote(std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json");
  for (const char* extra : {"", " --sample-time 0.01"}) {
    const Result line = ipend_cli("linearize " + model + " --at upright" + std::string(extra));
    const Result pretty = ipend_cli("linearize " + model + " --at upright --pretty" + std::string(extra));
    REQUIRE(line.code == 0);
    REQUIRE(pretty.code == 0);
    const json a = json::parse(line.out), b = json::parse(pretty.out);
    int zeros = 0;
    for (const char* key : {"A", "B"})
      for (std::size_t i = 0; i < a[key].size(); ++i)
        for (std::size_t k = 0; k < a[key][i].size(); ++k) {
          INFO(key << "(" << i << "," << k << ") one line " << a[key][i][k].dump() << ", pretty " << b[key][i][k].dump());
          CHECK(a[key][i][k].is_number_float());
          CHECK(b[key][i][k].is_number_float());
          CHECK(a[key][i][k].get<double>() == b[key][i][k].get<double>());
          zeros += a[key][i][k].get<double>() == 0.0;
        }
    CHECK(zeros > 0);  // the case the fix is about
  }
}

TEST_CASE("cli: linearize --dt gives Ad whose eigenvalues are e^(λ Ts) and --measure C") {
  const json c =
      parse_output(ipend_cli("linearize " + model_path("double.json") + " --at up-down"));
  const json d = parse_output(ipend_cli("linearize " + model_path("double.json") +
                                        " --at up-down --dt 0.01 --measure 0,1,2"));
  CHECK(d["dt"] == 0.01);
  const Eigen::VectorXcd lc = complex_of(c["eigenvalues"]), ld = complex_of(d["eigenvalues"]);
  REQUIRE(lc.size() == 6);
  REQUIRE(ld.size() == 6);
  for (int i = 0; i < 6; ++i) {
    double best = 1e300;
    for (int k = 0; k < 6; ++k) best = std::min(best, std::abs(std::exp(lc(i) * 0.01) - ld(k)));
    CHECK(best < 1e-7);
  }
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(3, 6);
  C(0, 0) = C(1, 1) = C(2, 2) = 1;
  CHECK(matrix_of(d["C"]) == C);
  CHECK(d["observable"] == true);
  // Off equilibrium the drift ż(z*, u*) is printed.
  const json off = parse_output(
      ipend_cli("linearize " + model_path("single.json") + " --at 0,0.1 --v 0,0.2 --u 0.5"));
  CHECK(off.contains("zdot"));
  CHECK(!off.contains("equilibrium"));
}

TEST_CASE("cli: equilibria of double.json: four - unstable modes = links up") {
  const json j = parse_output(ipend_cli("equilibria " + model_path("double.json")));
  REQUIRE(j.size() == 4);
  const char* names[] = {"upright", "down-up", "up-down", "downward"};
  const int ups[] = {2, 1, 1, 0};
  for (int k = 0; k < 4; ++k) {
    CHECK(j[static_cast<std::size_t>(k)]["name"] == names[k]);
    CHECK(j[static_cast<std::size_t>(k)]["unstable_modes"] == ups[k]);
    CHECK(j[static_cast<std::size_t>(k)]["stable"] == (ups[k] == 0));
    CHECK(j[static_cast<std::size_t>(k)]["eigenvalues"].size() == 6);
  }
}

TEST_CASE("cli: lqr prints a stabilizing gain whose closed loop matches A − BK") {
  for (const char* dt : {"", " --dt 0.01"}) {
    const std::string common = model_path("single.json") + " --at upright" + dt;
    const json lin = parse_output(ipend_cli("linearize " + common));
    const json j = parse_output(ipend_cli("lqr " + common + " --q-diag 10,100,1,1 --r 0.1"));
    const Eigen::MatrixXd A = matrix_of(lin["A"]), B = matrix_of(lin["B"]), K = matrix_of(j["K"]);
    REQUIRE(K.rows() == 1);
    REQUIRE(K.cols() == 4);
    const Eigen::VectorXcd l = Eigen::EigenSolver<Eigen::MatrixXd>(A - B * K).eigenvalues();
    const Eigen::VectorXcd printed = complex_of(j["closed_loop_eigenvalues"]);
    for (int i = 0; i < 4; ++i) {
      double best = 1e300;
      for (int k = 0; k < 4; ++k) best = std::min(best, std::abs(l(i) - printed(k)));
      CHECK(best < 1e-9);
      CHECK((*dt ? std::abs(l(i)) < 1 : l(i).real() < 0));
    }
    CHECK(j["riccati_residual"].get<double>() < 1e-12);
    // Nothing depends on x (A's column 0 is zero), so the (0,0) entry of the CARE reads
    // q_x − (BᵀX)_0²/r = 0: |K_x| = sqrt(q_x/r) = 10 (continuous design only).
    if (!*dt) CHECK(std::abs(K(0, 0)) == doctest::Approx(10.0).epsilon(1e-10));
  }
}

TEST_CASE("cli: linearize --discretization rk4 and euler give the one-step maps of A by hand") {
  // At an equilibrium every RK4 stage sits at z* with the same Jacobian A, so the step's Jacobian
  // is the Taylor polynomial I + hA + (hA)²/2 + (hA)³/6 + (hA)⁴/24, and the semi-implicit Euler
  // step's is [I + h² Dq, h (I + h Dv); h Dq, I + h Dv] (A = [0 I; Dq Dv]); B likewise.
  const std::string doubles = model_path("double.json");
  const double h = 0.02;
  const json c = parse_output(ipend_cli("linearize " + doubles + " --at up-down"));
  const Eigen::MatrixXd A = matrix_of(c["A"]), B = matrix_of(c["B"]);
  const Eigen::Index nz = A.rows(), nv = nz / 2;
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(nz, nz), hA = h * A;
  const Eigen::MatrixXd rk4_A = I + hA + hA * hA / 2 + hA * hA * hA / 6 + hA * hA * hA * hA / 24;
  const Eigen::MatrixXd rk4_B = (h * I + h * hA / 2 + h * hA * hA / 6 + h * hA * hA * hA / 24) * B;
  const json r = parse_output(
      ipend_cli("linearize " + doubles + " --at up-down --dt 0.02 --discretization rk4"));
  CHECK(r["discretization"] == "rk4");
  IPEND_CHECK_CLOSE(matrix_of(r["A"]), rk4_A, 1e-12, 1e-12);
  IPEND_CHECK_CLOSE(matrix_of(r["B"]), rk4_B, 1e-12, 1e-12);
  const Eigen::MatrixXd Dq = A.bottomLeftCorner(nv, nv), Dv = A.bottomRightCorner(nv, nv);
  const Eigen::MatrixXd Iv = Eigen::MatrixXd::Identity(nv, nv);
  Eigen::MatrixXd euler_A(nz, nz), euler_B(nz, 1);
  euler_A << Iv + h * h * Dq, h * (Iv + h * Dv), h * Dq, Iv + h * Dv;
  euler_B << h * h * B.bottomRows(nv), h * B.bottomRows(nv);
  const json e = parse_output(
      ipend_cli("linearize " + doubles + " --at up-down --dt 0.02 --discretization euler"));
  IPEND_CHECK_CLOSE(matrix_of(e["A"]), euler_A, 1e-13, 1e-13);
  IPEND_CHECK_CLOSE(matrix_of(e["B"]), euler_B, 1e-13, 1e-13);
  // Both approach the exact zero-order hold: RK4 to O(h⁵), Euler only to O(h²).
  const json z = parse_output(ipend_cli("linearize " + doubles + " --at up-down --dt 0.02"));
  CHECK(z["discretization"] == "zoh");
  const double rk4_gap = (matrix_of(r["A"]) - matrix_of(z["A"])).cwiseAbs().maxCoeff();
  const double euler_gap = (matrix_of(e["A"]) - matrix_of(z["A"])).cwiseAbs().maxCoeff();
  CHECK(rk4_gap < 1e-5);
  CHECK(euler_gap > 100 * rk4_gap);
  check_error("linearize " + doubles + " --discretization rk4",
              "--discretization: needs --sample-time");
}

TEST_CASE("cli: eval --derivatives prints the library's analytic derivatives") {
  const std::string doubles = model_path("double.json");
  const json j = parse_output(
      ipend_cli("eval " + doubles + " --q 0.1,0.5,-0.3 --v 0.2,-1,0.7 --force 0.4 --derivatives"));
  const Model<double> model(
      load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/double.json"));
  Data<double> data(model);
  forward_dynamics_derivatives(model, data, Eigen::Vector3d(0.1, 0.5, -0.3),
                               Eigen::Vector3d(0.2, -1, 0.7), 0.4);
  CHECK(matrix_of(j["dqdd_dq"]) == Eigen::MatrixXd(data.dqdd_dq));
  CHECK(matrix_of(j["dqdd_dv"]) == Eigen::MatrixXd(data.dqdd_dv));
  Eigen::VectorXd du(3);
  for (std::size_t i = 0; i < 3; ++i)
    du(static_cast<Eigen::Index>(i)) = j["dqdd_du"][i].get<double>();
  CHECK(du == data.dqdd_du);
  const json plain = parse_output(ipend_cli("eval " + doubles + " --q 0.1,0.5,-0.3"));
  CHECK(!plain.contains("dqdd_dq"));
}

TEST_CASE("cli: place puts the eigenvalues of A - BK at --poles - continuous and z-plane") {
  for (const char* dt : {"", " --sample-time 0.01"}) {
    const std::string common = model_path("double.json") + " --at upright" + dt;
    const json lin = parse_output(ipend_cli("linearize " + common));
    const std::string poles = *dt ? "0.9,0.85,0.8,0.95+0.1i,0.95-0.1i,0.7" : "-2,-3,-1+2i,-1-2i,-4,-5";
    const json j = parse_output(ipend_cli("place " + common + " --poles " + poles));
    const Eigen::MatrixXd A = matrix_of(lin["A"]), B = matrix_of(lin["B"]), K = matrix_of(j["K"]);
    REQUIRE(K.rows() == 1);
    REQUIRE(K.cols() == 6);
    const Eigen::VectorXcd wanted = parse_complex_list("poles", poles);
    CHECK(complex_of(j["poles"]) == wanted);
    // A − B K recomputed here from the printed linearization: its eigenvalues are the poles.
    const Eigen::VectorXcd l = Eigen::EigenSolver<Eigen::MatrixXd>(A - B * K).eigenvalues();
    for (Eigen::Index i = 0; i < 6; ++i) {
      double best = 1e300;
      for (Eigen::Index k = 0; k < 6; ++k) best = std::min(best, std::abs(l(k) - wanted(i)));
      CAPTURE(wanted(i));
      CHECK(best < 1e-8);
    }
    CHECK(j["placement_error"].get<double>() < 1e-8);
    CHECK(j.contains("dt") == (*dt != 0));
  }
}

TEST_CASE("cli: kalman prints lqe's gain for measured x and theta1 - and dlqe's with --sample-time") {
  const std::string single = model_path("single.json");
  const std::string noise = " --measure x,theta1 --process-noise 0,0,1e-4,1e-2 --measurement-noise 1e-8,1e-6";
  const Model<double> model(load_model(std::string(IPEND_SOURCE_DIR) + "/examples/models/single.json"));
  const Linearization<double> lin = linearize(model, equilibrium(model, "upright").q);
  Eigen::MatrixXd C = Eigen::MatrixXd::Zero(2, 4);
  C(0, 0) = C(1, 1) = 1.0;
  const Eigen::MatrixXd Q = Eigen::Vector4d(0, 0, 1e-4, 1e-2).asDiagonal();
  const Eigen::MatrixXd R = Eigen::Vector2d(1e-8, 1e-6).asDiagonal();
  for (const bool discrete : {false, true}) {
    CAPTURE(discrete);
    const json j = parse_output(ipend_cli("kalman " + single + noise + (discrete ? " --sample-time 0.01" : "")));
    const Kalman<double> k = discrete ? dlqe(c2d(lin, 0.01).A, C, Q, R) : lqe(lin.A, C, Q, R);
    const Eigen::MatrixXd L = matrix_of(j["L"]), P = matrix_of(j["P"]);
    REQUIRE(L.rows() == 4);
    REQUIRE(L.cols() == 2);
    CHECK((L - k.gain).norm() <= 1e-12 * k.gain.norm());
    CHECK((P - k.P).norm() <= 1e-12 * k.P.norm());
    CHECK(j["measure"] == json::array({"x", "theta1"}));
    CHECK(j.contains("Z") == discrete);
    // The estimator's eigenvalues are stable (inside the unit circle with --sample-time).
    for (const std::complex<double>& e : complex_of(j["estimator_eigenvalues"]))
      CHECK((discrete ? std::abs(e) < 1 : e.real() < 0));
  }
}

TEST_CASE("cli: control commands reject bad input with one line and exit code 2") {
  const std::string single = model_path("single.json");
  check_error("linearize " + single + " --at sideways", "--at: unknown equilibrium 'sideways'");
  check_error("linearize " + single + " --at 0,1,2",
              "--at: expected 2 numbers (x and 1 angle), got 3");
  check_error("linearize " + single + " --at 0,nan", "--at: 'nan' is not a finite number");
  check_error("linearize " + single + " --dt 0", "--sample-time: must be > 0, got 0");
  check_error("linearize " + single + " --measure 0,9", "measured[1]: must be in [0, 3], got 9");
  check_error("lqr " + single + " --q-diag 1,1,1", "--q-diag: expected 4 numbers");
  check_error("lqr " + single + " --q-diag 1,-1,1,1", "--q-diag: entry 1 must be >= 0, got -1");
  check_error("lqr " + single + " --r 0", "--r: must be > 0, got 0");
  check_error("lqr " + single + " --q-diag 0,1,1,1", "Riccati: no stabilizing solution");
  check_error("lqr " + single + " --q-diag 0,1,1,1 --dt 0.01", "Riccati: no stabilizing solution");
  check_error("equilibria /nonexistent.json", "/nonexistent.json: cannot open");
  check_error("place " + single + " --poles -1,-2,-3", "--poles: expected 4 (one per state), got 3");
  check_error("place " + single + " --poles -1,-2,-1+2i,-1-3i",
              "--poles: the complex pole -1+2i needs its conjugate");
  check_error("place " + single + " --poles -1,-2,-3,-4+", "--poles: '-4+' is not a number");
  check_error("place " + single + " --poles -1,-2,-3,-4 --at 0.1,0.3",
              "--at: the operating point is not an equilibrium");
  check_error("place " + single, "--poles is required");
  const std::string kal = "kalman " + single + " --process-noise 1,1,1,1 ";
  check_error(kal + "--measure x,thet --measurement-noise 1,1", "--measure: 'thet' is not a state");
  check_error(kal + "--measure x,x --measurement-noise 1,1", "--measure: 'x' is named twice");
  check_error(kal + "--measure x --measurement-noise 1,1", "--measurement-noise: expected 1 number");
  check_error(kal + "--measure x --measurement-noise 0", "--measurement-noise: entry 0 must be > 0");
  check_error("kalman " + single + " --process-noise 1,-1,1,1 --measure x --measurement-noise 1",
              "--process-noise: entry 1 must be >= 0");
  check_error(kal + "--measure theta1 --measurement-noise 1",
              "--measure: the measured outputs do not see the mode");
}

#endif

}  // namespace ipend_test_cli_control
