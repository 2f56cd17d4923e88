// SPDX-License-Identifier: MIT
// hapticon-cli fk / ik / jacobian / dynamics, driven in-process through runCli() and once through
// the real executable. Every number is checked against a computation made here from the device
// description's parameters (closure equations, rotation products, finite differences, body
// energies), not against values copied from the code.

#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "cli_run.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "matrix_compare.hpp"

namespace hapticon::cli {
namespace {

using core::Mat3;
using core::Mat6;
using core::Vec3;
using core::Vec6;
using nlohmann::json;
using test::matricesNear;

// runCli() in this process (tests/support/cli_run.hpp).
using Result = test::CliResult;
const auto run = test::runCliInProcess;

// Runs a command that must succeed: exit 0, nothing on stderr, one JSON document on stdout.
json runOk(const std::vector<std::string>& args) {
  const Result r = run(args);
  std::string cmd;
  for (const std::string& a : args)
    cmd += a + ' ';
  EXPECT_EQ(r.code, 0) << cmd << "\nstderr: " << r.err;
  EXPECT_EQ(r.err, "") << cmd;
  if (r.code != 0) return json::object();
  return json::parse(r.out);
}

// "a,b,c" with every digit a double needs to round-trip.
template <typename Derived>
std::string list(const Eigen::MatrixBase<Derived>& v) {
  std::string s;
  char buf[40];
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.17g", double(v(i)));
    if (i > 0) s += ',';
    s += buf;
  }
  return s;
}

Eigen::VectorXd vec(const json& j) {
  EXPECT_TRUE(j.is_array()) << j.dump();
  Eigen::VectorXd v(static_cast<Eigen::Index>(j.size()));
  for (std::size_t i = 0; i < j.size(); ++i)
    v(static_cast<Eigen::Index>(i)) = j.at(i).get<double>();
  return v;
}

Eigen::MatrixXd mat(const json& j) {
  EXPECT_TRUE(j.is_array() && !j.empty()) << j.dump();
  const std::size_t cols = j.at(0).size();
  Eigen::MatrixXd m(static_cast<Eigen::Index>(j.size()), static_cast<Eigen::Index>(cols));
  for (std::size_t i = 0; i < j.size(); ++i) {
    EXPECT_EQ(j.at(i).size(), cols) << "row " << i << " of " << j.dump();
    for (std::size_t k = 0; k < cols; ++k) {
      m(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = j.at(i).at(k).get<double>();
    }
  }
  return m;
}

// The test's own rotation matrices (not core::rotX & co).
Mat3 rx(double a) {
  Mat3 r;
  r << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  return r;
}
Mat3 ry(double a) {
  Mat3 r;
  r << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  return r;
}
Mat3 rz(double a) {
  Mat3 r;
  r << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

const core::DeviceModel& reference() {
  static const core::DeviceModel m = core::referenceDevice();
  return m;
}

Vec3 armDir(const core::DeviceModel& m, int i) {
  const double phi = m.delta.arm_azimuth[static_cast<std::size_t>(i)];
  return Vec3(std::cos(phi), std::sin(phi), 0.0);
}

// Every body of the model at q, with the platform centre p (from the CLI's fk, checked
// separately against the closure equations).
struct Bodies {
  std::array<Vec3, 3> A, E, C;  // shoulders, elbows, platform attachments [m]
  Vec3 p;
  std::array<Vec3, 3> com;  // wrist bodies' centres of mass [m]
  std::array<Mat3, 3> R;    // link 4, link 5, link 6 orientations
  Vec3 handle;
};

Bodies bodies(const core::DeviceModel& m, const Vec6& q, const Vec3& p) {
  Bodies b;
  const Vec3 z = Vec3::UnitZ();
  for (int i = 0; i < 3; ++i) {
    const Vec3 u = armDir(m, i);
    const auto k = static_cast<std::size_t>(i);
    b.A[k] = m.delta.base_radius * u;
    b.E[k] = b.A[k] + m.delta.upper_arm * (std::cos(q(i)) * u + std::sin(q(i)) * z);
    b.C[k] = p + m.delta.platform_radius * u;
  }
  b.p = p;
  b.R[0] = rz(q(3));
  b.R[1] = b.R[0] * ry(q(4));
  b.R[2] = b.R[1] * rx(q(5));
  const std::array<Vec3, 3> origin{p, p + b.R[0] * m.wrist.t5,
                                   p + b.R[0] * m.wrist.t5 + b.R[1] * m.wrist.t6};
  for (std::size_t k = 0; k < 3; ++k)
    b.com[k] = origin[k] + b.R[k] * m.inertia.wrist[k].com;
  b.handle = origin[2] + b.R[2] * m.wrist.th;
  return b;
}

Vec3 cliPlatform(const Vec6& q, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = extra;
  args.push_back("fk");
  args.push_back("--q=" + list(q));
  const json doc = runOk(args);
  return vec(doc.at("platform"));
}

// Gravitational potential of every body [J], zero at the base origin height.
double potential(const core::DeviceModel& m, const Vec6& q) {
  const Bodies b = bodies(m, q, cliPlatform(q));
  const Vec3& g = m.gravity.g;
  double V = -m.inertia.platform_mass * g.dot(b.p);
  for (std::size_t i = 0; i < 3; ++i) {
    V -= m.inertia.upper_arm_mass * g.dot(0.5 * (b.A[i] + b.E[i]));
    V -= m.inertia.forearm_mass * g.dot(0.5 * (b.E[i] + b.C[i]));
    V -= m.inertia.wrist[i].mass * g.dot(b.com[i]);
  }
  return V;
}

// Kinetic energy [J] at (q, qd): body velocities by central differences of the positions along
// qd, angular velocities of the wrist from its joint axes.
double kinetic(const core::DeviceModel& m, const Vec6& q, const Vec6& qd) {
  const double h = 1e-6;
  const Bodies bp = bodies(m, q + h * qd, cliPlatform(q + h * qd));
  const Bodies bm = bodies(m, q - h * qd, cliPlatform(q - h * qd));
  const Bodies b0 = bodies(m, q, cliPlatform(q));
  auto rate = [h](const Vec3& plus, const Vec3& minus) -> Vec3 { return (plus - minus) / (2 * h); };
  auto rod = [](double mass, const Vec3& va, const Vec3& vb) {
    return mass / 6.0 * (va.squaredNorm() + va.dot(vb) + vb.squaredNorm());
  };
  double T = 0.5 * m.inertia.motor_inertia * qd.squaredNorm();
  T += 0.5 * m.inertia.platform_mass * rate(bp.p, bm.p).squaredNorm();
  for (std::size_t i = 0; i < 3; ++i) {
    const Vec3 vE = rate(bp.E[i], bm.E[i]);
    T += rod(m.inertia.upper_arm_mass, Vec3::Zero(), vE);
    T += rod(m.inertia.forearm_mass, vE, rate(bp.C[i], bm.C[i]));
  }
  const Vec3 w4 = qd(3) * Vec3::UnitZ();
  const Vec3 w5 = w4 + qd(4) * (b0.R[0] * Vec3::UnitY());
  const Vec3 w6 = w5 + qd(5) * (b0.R[1] * Vec3::UnitX());
  const std::array<Vec3, 3> w{w4, w5, w6};
  for (std::size_t k = 0; k < 3; ++k) {
    const core::WristBody& body = m.inertia.wrist[k];
    const Mat3 I = b0.R[k] * body.inertia * b0.R[k].transpose();
    T += 0.5 * body.mass * rate(bp.com[k], bm.com[k]).squaredNorm() + 0.5 * w[k].dot(I * w[k]);
  }
  return T;
}

// Seeded configurations inside the joint box, a margin away from the limits and from the
// wrist's gimbal lock (q5 = +-90 deg).
std::vector<Vec6> configurations(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> shoulder(core::degToRad(-40), core::degToRad(85));
  std::uniform_real_distribution<double> wrist(core::degToRad(-80), core::degToRad(80));
  std::vector<Vec6> qs;
  for (int k = 0; k < n; ++k) {
    Vec6 q;
    for (int i = 0; i < 3; ++i)
      q(i) = shoulder(rng);
    for (int i = 3; i < 6; ++i)
      q(i) = wrist(rng);
    qs.push_back(q);
  }
  return qs;
}

// ---------------------------------------------------------------------------------------------
// fk

TEST(CliFk, HomeMatchesTheDeviceModelDocument) {
  const json doc = runOk({"fk", "--q=0,0,0,0,0,0"});
  // docs/device-model.md: p = (0, 0, 0.131718) m, handle (0, 0.042, 0.248218) m at q = 0.
  EXPECT_TRUE(matricesNear(vec(doc.at("platform")), Vec3(0, 0, 0.131718), 1e-6));
  EXPECT_TRUE(matricesNear(vec(doc.at("handle")), Vec3(0, 0.042, 0.248218), 1e-6));
  EXPECT_TRUE(matricesNear(mat(doc.at("rotation")), Mat3::Identity(), 1e-15));
  EXPECT_EQ(doc.at("within_limits"), true);
  EXPECT_EQ(doc.at("outside_limits"), json::array());
}

TEST(CliFk, PoseSatisfiesClosureAndTheWristChain) {
  const core::DeviceModel& m = reference();
  for (const Vec6& q : configurations(12, 2026)) {
    SCOPED_TRACE("q = " + list(q));
    const json doc = runOk({"fk", "--q=" + list(q)});
    const Vec3 p = vec(doc.at("platform"));
    const Bodies b = bodies(m, q, p);
    std::array<Vec3, 3> centre;
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR((b.C[i] - b.E[i]).norm(), m.delta.forearm, 1e-12) << "arm " << i;
      centre[i] = b.E[i] - m.delta.platform_radius * armDir(m, static_cast<int>(i));
    }
    // Of the two intersections (mirror images in the plane of the sphere centres), the
    // larger-z one.
    Vec3 normal = (centre[1] - centre[0]).cross(centre[2] - centre[0]);
    if (normal.z() < 0) normal = -normal;
    EXPECT_GT((p - centre[0]).dot(normal), 0.0);

    const Mat3 R = mat(doc.at("rotation"));
    EXPECT_TRUE(matricesNear(R * R.transpose(), Mat3::Identity(), 1e-14));
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
    EXPECT_TRUE(matricesNear(R, rz(q(3)) * ry(q(4)) * rx(q(5)), 1e-14));
    EXPECT_TRUE(matricesNear(vec(doc.at("handle")), b.handle, 1e-14));
    EXPECT_EQ(doc.at("within_limits"), true);
  }
}

TEST(CliFk, SeventhValueIsTheGripperAndOnlyCheckedAgainstItsLimits) {
  const json six = runOk({"fk", "--q=0.1,0.2,0.3,0.4,0.5,0.6"});
  const json seven = runOk({"fk", "--q=0.1,0.2,0.3,0.4,0.5,0.6,0.2"});
  EXPECT_EQ(six.at("handle"), seven.at("handle"));
  EXPECT_EQ(six.at("rotation"), seven.at("rotation"));
  EXPECT_EQ(seven.at("within_limits"), true);
  const double gripper_over = reference().limits.upper(6) + 0.1;
  const json over = runOk({"fk", "--q=0.1,0.2,0.3,0.4,0.5,0.6," + std::to_string(gripper_over)});
  EXPECT_EQ(over.at("within_limits"), false);
  EXPECT_EQ(over.at("outside_limits"), json::array({7}));
  EXPECT_EQ(over.at("handle"), six.at("handle"));
}

TEST(CliFk, OutsideTheJointLimitsIsReportedNotRefused) {
  const core::DeviceModel& m = reference();
  // Exactly at the lower limits: inside.
  const json at = runOk({"fk", "--q=" + list(m.limits.lower.head<6>())});
  EXPECT_EQ(at.at("within_limits"), true);
  Vec6 q = Vec6::Zero();
  q(1) = m.limits.upper(1) + 0.05;
  q(4) = m.limits.lower(4) - 0.05;
  const json doc = runOk({"fk", "--q=" + list(q)});
  EXPECT_EQ(doc.at("within_limits"), false);
  EXPECT_EQ(doc.at("outside_limits"), json::array({2, 5}));
  EXPECT_TRUE(matricesNear(mat(doc.at("rotation")), rz(q(3)) * ry(q(4)) * rx(q(5)), 1e-14));
}

// ---------------------------------------------------------------------------------------------
// ik

TEST(CliIk, InvertsFk) {
  for (const Vec6& q : configurations(12, 7)) {
    SCOPED_TRACE("q = " + list(q));
    const Vec3 p = cliPlatform(q);
    const json doc = runOk({"ik", "--platform=" + list(p)});
    EXPECT_TRUE(matricesNear(vec(doc.at("theta")), q.head<3>(), 1e-9));
    EXPECT_EQ(doc.at("within_limits"), true);
  }
}

TEST(CliIk, HomePointGivesZeroAngles) {
  const json doc = runOk({"ik", "--platform=0,0,0.131718"});
  EXPECT_TRUE(matricesNear(vec(doc.at("theta")), Vec3::Zero(), 1e-5));
}

// ---------------------------------------------------------------------------------------------
// jacobian

TEST(CliJacobian, MatchesFiniteDifferencesOfFk) {
  const double h = 1e-6;
  for (const Vec6& q : configurations(6, 99)) {
    SCOPED_TRACE("q = " + list(q));
    const json doc = runOk({"jacobian", "--q=" + list(q)});
    const Eigen::MatrixXd Jd = mat(doc.at("delta"));
    const Eigen::MatrixXd Jh = mat(doc.at("handle"));
    ASSERT_EQ(Jd.rows(), 3);
    ASSERT_EQ(Jd.cols(), 3);
    ASSERT_EQ(Jh.rows(), 6);
    ASSERT_EQ(Jh.cols(), 6);

    const Mat3 R = mat(runOk({"fk", "--q=" + list(q)}).at("rotation"));
    Mat6 fd;
    Mat3 fd_delta;
    for (int k = 0; k < 6; ++k) {
      const Vec6 dq = h * Vec6::Unit(k);
      const json plus = runOk({"fk", "--q=" + list(q + dq)});
      const json minus = runOk({"fk", "--q=" + list(q - dq)});
      fd.col(k).head<3>() = (vec(plus.at("handle")) - vec(minus.at("handle"))) / (2 * h);
      const Mat3 W = (mat(plus.at("rotation")) - mat(minus.at("rotation"))) / (2 * h) *
                     R.transpose();  // skew(omega)
      fd.col(k).tail<3>() << 0.5 * (W(2, 1) - W(1, 2)), 0.5 * (W(0, 2) - W(2, 0)),
          0.5 * (W(1, 0) - W(0, 1));
      if (k < 3) {
        fd_delta.col(k) = (vec(plus.at("platform")) - vec(minus.at("platform"))) / (2 * h);
      }
    }
    EXPECT_TRUE(matricesNear(Jh, fd, 1e-8));
    EXPECT_TRUE(matricesNear(Jd, fd_delta, 1e-8));

    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jd);
    const double cond = svd.singularValues()(0) / svd.singularValues()(2);
    EXPECT_NEAR(doc.at("delta_condition").get<double>(), cond, 1e-9 * cond);
  }
}

// ---------------------------------------------------------------------------------------------
// dynamics

json dynamics(const Vec6& q, const Vec6& qd, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = extra;
  args.insert(args.end(), {"dynamics", "--q=" + list(q), "--qd=" + list(qd)});
  return runOk(args);
}

Mat6 cliInertia(const Vec6& q) {
  return mat(dynamics(q, Vec6::Zero()).at("B"));
}

TEST(CliDynamics, InertiaIsSymmetricPositiveDefiniteAndMatchesTheBodiesKineticEnergy) {
  const core::DeviceModel& m = reference();
  for (const Vec6& q : configurations(3, 5)) {
    SCOPED_TRACE("q = " + list(q));
    const json doc = dynamics(q, Vec6::Zero());
    const Mat6 B = mat(doc.at("B"));
    EXPECT_TRUE(matricesNear(B, Mat6(B.transpose()), 1e-15));
    const Eigen::SelfAdjointEigenSolver<Mat6> eig(B);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << eig.eigenvalues().transpose();

    // B from T = 1/2 qd^T B qd by polarisation over the unit rates.
    Mat6 fromEnergy;
    for (int i = 0; i < 6; ++i)
      fromEnergy(i, i) = 2 * kinetic(m, q, Vec6::Unit(i));
    for (int i = 0; i < 6; ++i) {
      for (int j = i + 1; j < 6; ++j) {
        const double both = 2 * kinetic(m, q, Vec6::Unit(i) + Vec6::Unit(j));
        fromEnergy(i, j) = fromEnergy(j, i) = 0.5 * (both - fromEnergy(i, i) - fromEnergy(j, j));
      }
    }
    EXPECT_TRUE(matricesNear(B, fromEnergy, 1e-10, 1e-7));
  }
}

TEST(CliDynamics, CoriolisIsTheChristoffelFormOfB) {
  const double h = 1e-6;
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> rate(-3.0, 3.0);
  for (const Vec6& q : configurations(3, 11)) {
    SCOPED_TRACE("q = " + list(q));
    Vec6 qd;
    for (int i = 0; i < 6; ++i)
      qd(i) = rate(rng);
    const Vec6 C = vec(dynamics(q, qd).at("C"));

    // C qd = Bdot qd - 1/2 d(qd^T B qd)/dq, with B from the CLI at neighbouring configurations.
    const Mat6 Bdot = (cliInertia(q + h * qd) - cliInertia(q - h * qd)) / (2 * h);
    Vec6 grad;
    for (int k = 0; k < 6; ++k) {
      const Vec6 dq = h * Vec6::Unit(k);
      grad(k) = (qd.dot(cliInertia(q + dq) * qd) - qd.dot(cliInertia(q - dq) * qd)) / (2 * h);
    }
    const Vec6 expected = Bdot * qd - 0.5 * grad;
    EXPECT_TRUE(matricesNear(C, expected, 1e-8, 1e-6));

    EXPECT_TRUE(matricesNear(vec(dynamics(q, Vec6::Zero()).at("C")), Vec6::Zero(), 1e-15));
    EXPECT_TRUE(matricesNear(vec(dynamics(q, 2 * qd).at("C")), Vec6(4 * C), 1e-12, 1e-9));
  }
}

TEST(CliDynamics, GravityIsTheGradientOfThePotentialEnergy) {
  const core::DeviceModel& m = reference();
  const double h = 1e-6;
  for (const Vec6& q : configurations(3, 17)) {
    SCOPED_TRACE("q = " + list(q));
    const json doc = dynamics(q, Vec6::Zero());
    const Vec6 G = vec(doc.at("G"));
    Vec6 fromBodies;
    Vec6 fromCore;
    for (int k = 0; k < 6; ++k) {
      const Vec6 dq = h * Vec6::Unit(k);
      fromBodies(k) = (potential(m, q + dq) - potential(m, q - dq)) / (2 * h);
      double vp = 0.0;
      double vm = 0.0;
      ASSERT_EQ(core::potentialEnergy(m, q + dq, vp), core::KinStatus::Ok);
      ASSERT_EQ(core::potentialEnergy(m, q - dq, vm), core::KinStatus::Ok);
      fromCore(k) = (vp - vm) / (2 * h);
    }
    EXPECT_TRUE(matricesNear(G, fromBodies, 1e-8));
    EXPECT_TRUE(matricesNear(G, fromCore, 1e-8));
    // The reference device has no springs.
    EXPECT_TRUE(matricesNear(vec(doc.at("spring")), Vec6::Zero(), 0.0));
  }
}

// A description file written for one test, removed afterwards.
class TempFile {
 public:
  TempFile(const std::string& name, const std::string& text)
      : path_(std::filesystem::path(::testing::TempDir()) /
              ("hapticon_cli_" + std::to_string(::getpid()) + "_" + name)) {
    std::ofstream(path_) << text;
  }
  ~TempFile() {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

TEST(CliDynamics, SpringsOfAnotherDeviceFileAndGravityWithoutThem) {
  core::DeviceModel sprung = reference();
  sprung.springs.enabled = true;
  sprung.springs.stiffness = {0.5, 0.75, 1.25};
  sprung.springs.rest_angle = {0.1, -0.2, 0.3};
  const TempFile file("sprung.json", core::deviceModelToJson(sprung));

  const Vec6 q = configurations(1, 3).front();
  const Vec6 qd = Vec6::Constant(0.4);
  const json plain = dynamics(q, qd);
  const json doc = dynamics(q, qd, {"--device=" + file.path()});
  Vec6 expected = Vec6::Zero();
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<std::size_t>(i);
    expected(i) = -sprung.springs.stiffness[k] * (q(i) - sprung.springs.rest_angle[k]);
  }
  EXPECT_TRUE(matricesNear(vec(doc.at("spring")), expected, 1e-15, 1e-14));
  EXPECT_EQ(doc.at("G"), plain.at("G"));  // G excludes the springs
  EXPECT_EQ(doc.at("B"), plain.at("B"));
  EXPECT_EQ(doc.at("C"), plain.at("C"));

  // --device may also follow the subcommand.
  const json after =
      runOk({"dynamics", "--q=" + list(q), "--qd=" + list(qd), "--device", file.path()});
  EXPECT_EQ(after.at("spring"), doc.at("spring"));
}

// ---------------------------------------------------------------------------------------------
// Bad input: exit status 2, exactly one line on stderr naming the option and saying what is
// wrong (`also`: every call says what the line must explain), nothing on stdout.

void expectBadInput(const std::vector<std::string>& args, const std::string& names,
                    const std::string& also) {
  std::string cmd;
  for (const std::string& a : args)
    cmd += a + ' ';
  SCOPED_TRACE(cmd);
  const Result r = run(args);
  EXPECT_EQ(r.code, 2);
  EXPECT_EQ(r.out, "");
  ASSERT_FALSE(r.err.empty());
  EXPECT_EQ(r.err.back(), '\n');
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(names), std::string::npos) << r.err;
  ASSERT_FALSE(also.empty()) << "say what the message must explain";
  EXPECT_NE(r.err.find(also), std::string::npos) << r.err;
}

TEST(CliBadInput, MalformedJointLists) {
  expectBadInput({"fk"}, "--q", "--q is required");
  expectBadInput({"fk", "--q=1,2,3"}, "--q", "expected 6 or 7 comma-separated numbers");
  expectBadInput({"fk", "--q=0,0,0,0,0,0,0,0"}, "--q", "got 8 numbers");
  expectBadInput({"fk", "--q=0,0,abc,0,0,0"}, "--q", "item 3 'abc'");
  expectBadInput({"fk", "--q=0,0,0,nan,0,0"}, "--q", "item 4 'nan' is not a finite number");
  expectBadInput({"fk", "--q=0,0,0,0,inf,0"}, "--q", "item 5 'inf' is not a finite number");
  expectBadInput({"fk", "--q=0,0,0,0,0,-inf"}, "--q", "item 6 '-inf' is not a finite number");
  expectBadInput({"fk", "--q=1e999,0,0,0,0,0"}, "--q", "item 1 '1e999' is not a finite number");
  expectBadInput({"fk", "--q=0,,0,0,0,0"}, "--q", "item 2 ''");
  expectBadInput({"fk", "--q="}, "--q", "missing");
  expectBadInput({"fk", "--q=0 0 0 0 0 0"}, "--q", "item 1 '0 0 0 0 0 0' is not a finite number");
  expectBadInput({"jacobian", "--q=0,0"}, "--q", "got 2 numbers");
  expectBadInput({"jacobian"}, "--q", "--q is required");
  expectBadInput({"dynamics", "--qd=0,0,0,0,0,0"}, "--q", "--q is required");
  expectBadInput({"dynamics", "--q=0,0,0,0,0,0"}, "--qd", "--qd is required");
  expectBadInput({"dynamics", "--q=0,0,0,0,0,0", "--qd=1,2,3"}, "--qd", "got 3 numbers");
  expectBadInput({"dynamics", "--q=0,0,0,0,0,0", "--qd=1,2,3,4,5,x"}, "--qd", "item 6 'x'");
  expectBadInput({"dynamics", "--q=0,0,0,0,nan,0", "--qd=0,0,0,0,0,0"}, "--q",
                 "item 5 'nan' is not a finite number");
}

TEST(CliBadInput, MalformedPoints) {
  expectBadInput({"ik"}, "--platform", "--platform is required");
  expectBadInput({"ik", "--platform=0,0"}, "--platform", "expected 3 comma-separated numbers");
  expectBadInput({"ik", "--platform=0,0,0.1,0"}, "--platform", "got 4 numbers");
  expectBadInput({"ik", "--platform=0,nan,0.1"}, "--platform",
                 "item 2 'nan' is not a finite number");
}

TEST(CliBadInput, UnreachablePoint) {
  expectBadInput({"ik", "--platform=0,0,1"}, "--platform",
                 std::string(core::toString(core::KinStatus::Unreachable)));
  expectBadInput({"ik", "--platform=0.4,0,0.1"}, "--platform",
                 std::string(core::toString(core::KinStatus::Unreachable)));
}

// Shoulder angles whose three spheres (centres E_i - r u_i, radius L) have no common point: the
// circumradius of the centres exceeds L. Found by a scan here, not by asking the code.
Vec3 openDelta(const core::DeviceModel& m) {
  const double L = m.delta.forearm;
  for (int a = -18; a < 18; ++a) {
    for (int b = -18; b < 18; ++b) {
      for (int c = -18; c < 18; ++c) {
        const Vec3 theta = Vec3(double(a), double(b), double(c)) * (core::kPi / 18);
        std::array<Vec3, 3> s;
        for (int i = 0; i < 3; ++i) {
          const Vec3 u = armDir(m, i);
          s[static_cast<std::size_t>(i)] =
              (m.delta.base_radius - m.delta.platform_radius) * u +
              m.delta.upper_arm * (std::cos(theta(i)) * u + std::sin(theta(i)) * Vec3::UnitZ());
        }
        const Vec3 ab = s[1] - s[0];
        const Vec3 ac = s[2] - s[0];
        const Vec3 bc = s[2] - s[1];
        const double twice_area = ab.cross(ac).norm();
        if (twice_area < 1e-9) continue;
        const double circumradius = ab.norm() * ac.norm() * bc.norm() / (2 * twice_area);
        if (circumradius > 1.5 * L) return theta;
      }
    }
  }
  return Vec3::Zero();
}

TEST(CliBadInput, ConfigurationWhereTheDeltaCannotClose) {
  const Vec3 theta = openDelta(reference());
  ASSERT_FALSE(theta.isZero()) << "the scan found no open configuration";
  Vec6 q = Vec6::Zero();
  q.head<3>() = theta;
  const std::string no_intersection(core::toString(core::KinStatus::NoIntersection));
  for (const char* command : {"fk", "jacobian"}) {
    expectBadInput({command, "--q=" + list(q)}, "--q", no_intersection);
  }
  expectBadInput({"dynamics", "--q=" + list(q), "--qd=0,0,0,0,0,0"}, "--q", no_intersection);
}

TEST(CliBadInput, DeviceFiles) {
  const std::string missing = ::testing::TempDir() + "hapticon_cli_no_such_dir/device.json";
  expectBadInput({"--device=" + missing, "fk", "--q=0,0,0,0,0,0"}, "--device",
                 missing + ": cannot open file");

  const TempFile malformed("malformed.json", "{\"format_version\": 1,\n \"name\": ");
  expectBadInput({"--device", malformed.path(), "ik", "--platform=0,0,0.13"}, "--device",
                 malformed.path() + ": line 2, column 10: malformed JSON");  // the end of the text

  json bad = json::parse(core::deviceModelToJson(reference()));
  bad["delta"]["forearm"] = -0.2;
  const TempFile invalid("invalid.json", bad.dump(2));
  expectBadInput({"--device=" + invalid.path(), "jacobian", "--q=0,0,0,0,0,0"}, "--device",
                 "/delta/forearm");
}

TEST(CliBadInput, CommandLineItself) {
  expectBadInput({}, "subcommand", "A subcommand is required");
  expectBadInput({"frobnicate"}, "unknown command 'frobnicate'", "fk, ik, jacobian, dynamics");
  expectBadInput({"--device", "x.json"}, "subcommand", "A subcommand is required");
  expectBadInput({"fk", "--q=0,0,0,0,0,0", "--bogus"}, "--bogus", "was not expected");
}

TEST(CliHelp, DescribesCommandsOptionsAndExitStatus) {
  const Result top = run({"--help"});
  EXPECT_EQ(top.code, 0);
  EXPECT_EQ(top.err, "");
  for (const char* word : {"fk", "ik", "jacobian", "dynamics", "--device"}) {
    EXPECT_NE(top.out.find(word), std::string::npos) << word << " in\n" << top.out;
  }
  const Result fk = run({"fk", "--help"});
  EXPECT_EQ(fk.code, 0);
  for (const char* word : {"--q", "gripper", "within_limits", "Exit status"}) {
    EXPECT_NE(fk.out.find(word), std::string::npos) << word << " in\n" << fk.out;
  }
  const Result dyn = run({"dynamics", "--help"});
  EXPECT_NE(dyn.out.find("--qd"), std::string::npos) << dyn.out;
}

// ---------------------------------------------------------------------------------------------
// The real executable, end to end.

TEST(CliExecutable, StatusAndStreamsEndToEnd) {
  const Result ok = test::runCliExecutable({"fk", "--q=0,0,0,0,0,0"});
  EXPECT_EQ(ok.code, 0) << ok.err;
  EXPECT_EQ(ok.err, "");
  const json doc = json::parse(ok.out);
  EXPECT_TRUE(matricesNear(vec(doc.at("handle")), Vec3(0, 0.042, 0.248218), 1e-6));

  const Result bad = test::runCliExecutable({"ik", "--platform=0,0"});
  EXPECT_EQ(bad.code, 2);
  EXPECT_EQ(bad.out, "");
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << bad.err;
  EXPECT_NE(bad.err.find("--platform"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace hapticon::cli
