// SPDX-License-Identifier: MIT
// hapticon-cli fk | ik | jacobian | dynamics: the kinematics and dynamics of hapticon::core on
// the command line. Every command prints one JSON document on stdout (SI units: m, rad, s, kg,
// N·m); bad input is a CliError (exit status 2, one line on stderr, nothing on stdout).
//
// Joint limits are not an error: a configuration outside the device's joint limits is still a
// valid point of the model (the simulator and the analysis tools go there on purpose), so the
// output carries "within_limits" and "outside_limits" (1-based joint numbers) instead.

#include <cstddef>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "cli_app.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"

namespace hapticon::cli {
namespace {

constexpr const char* kJointsHelp =
    "Joint angles q1..q6 [rad], comma-separated: shoulders q1-q3, wrist q4-q6 "
    "(R = Rz(q4) Ry(q5) Rx(q6)). A 7th value, the gripper, is accepted and only checked "
    "against its joint limits.";

constexpr const char* kFooter =
    "Output: one JSON document on stdout, SI units (m, rad, s, kg, N*m), base frame of the "
    "device (z toward the operator, x up), matrices as arrays of rows.\n"
    "Joint limits: a configuration outside the device's limits is computed anyway and reported "
    "as \"within_limits\": false with the 1-based joints in \"outside_limits\".\n"
    "Exit status: 0 success; 2 bad input (malformed or wrong number of values, NaN/inf, "
    "unreachable or invalid configuration, bad --device file), with one line on stderr and "
    "nothing on stdout; 1 internal error.";

std::string formatValues(const double* v, std::size_t n) {
  std::ostringstream os;
  os.precision(6);
  os << '(';
  for (std::size_t i = 0; i < n; ++i)
    os << (i ? ", " : "") << v[i];
  os << ')';
  return os.str();
}

// Joints q (6 or 7 values, the 7th the gripper) as the model's Vec6 plus the raw values.
struct Joints {
  core::Vec6 q6 = core::Vec6::Zero();
  std::vector<double> values;
};

Joints parseJoints(const std::string& text, const std::string& option) {
  Joints j;
  j.values = parseNumberList(text, core::kModelJoints, core::kAllJoints, option);
  for (int i = 0; i < core::kModelJoints; ++i)
    j.q6(i) = j.values[static_cast<std::size_t>(i)];
  return j;
}

// Adds "within_limits" and "outside_limits" for the first values.size() joints (from joint 1).
void addLimits(nlohmann::json& doc, const core::DeviceModel& m, const std::vector<double>& values) {
  nlohmann::json outside = nlohmann::json::array();
  for (std::size_t i = 0; i < values.size() && i < std::size_t(core::kAllJoints); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    if (values[i] < m.limits.lower(k) || values[i] > m.limits.upper(k)) outside.push_back(i + 1);
  }
  doc["within_limits"] = outside.empty();
  doc["outside_limits"] = outside;
}

[[noreturn]] void failConfiguration(const std::string& option, const std::string& what,
                                    core::KinStatus status, const std::string& expected) {
  throw CliError(option + ": " + what + ": " + std::string(core::toString(status)) + " (expected " +
                 expected + ")");
}

void checkQ(core::KinStatus status, const Joints& j, const std::string& option) {
  if (status == core::KinStatus::Ok) return;
  if (status == core::KinStatus::Singular) {
    failConfiguration(option,
                      "singular configuration at q = " + formatValues(j.q6.data(), 6) + " rad",
                      status, "a configuration away from the delta's singularities");
  }
  failConfiguration(option,
                    "invalid configuration at q1-q3 = " + formatValues(j.q6.data(), 3) + " rad",
                    status, "shoulder angles at which the delta closes");
}

CLI::App* addCommand(CLI::App& app, const std::string& name, const std::string& description) {
  CLI::App* sub = app.add_subcommand(name, description);
  sub->footer(kFooter);
  return sub;
}

void registerFk(CLI::App& app, CliContext& ctx) {
  auto q_text = std::make_shared<std::string>();
  CLI::App* sub = addCommand(app, "fk",
                             "Forward kinematics: platform centre and handle point [m] and the "
                             "handle's rotation matrix (base frame).\n"
                             "Prints {\"platform\": [x,y,z], \"handle\": [x,y,z], \"rotation\": "
                             "3x3, \"within_limits\", \"outside_limits\"}.");
  sub->add_option("--q", *q_text, kJointsHelp)->required()->type_name("Q1,...,Q6");
  sub->callback([&ctx, q_text] {
    ctx.action = [&ctx, q_text] {
      const Joints j = parseJoints(*q_text, "--q");
      const core::DeviceModel& m = ctx.model();
      core::HandlePose pose;
      checkQ(core::handleForward(m, j.q6, pose), j, "--q");
      nlohmann::json doc;
      doc["platform"] = toJson(pose.platform);
      doc["handle"] = toJson(pose.position);
      doc["rotation"] = toJson(pose.rotation);
      addLimits(doc, m, j.values);
      ctx.print(doc);
    };
  });
}

void registerIk(CLI::App& app, CliContext& ctx) {
  auto p_text = std::make_shared<std::string>();
  CLI::App* sub = addCommand(app, "ik",
                             "Delta inverse kinematics (elbow-out branch): shoulder angles [rad], "
                             "wrapped to (-pi, pi], that put the platform centre at a point.\n"
                             "Prints {\"theta\": [t1,t2,t3], \"within_limits\", "
                             "\"outside_limits\"}.");
  sub->add_option("--platform", *p_text, "Platform centre x,y,z [m], base frame")
      ->required()
      ->type_name("X,Y,Z");
  sub->callback([&ctx, p_text] {
    ctx.action = [&ctx, p_text] {
      const std::vector<double> v = parseNumberList(*p_text, 3, "--platform");
      const core::Vec3 p(v[0], v[1], v[2]);
      const core::DeviceModel& m = ctx.model();
      core::Vec3 theta;
      const core::KinStatus status = core::deltaInverse(m, p, theta);
      if (status != core::KinStatus::Ok) {
        failConfiguration("--platform", "point " + formatValues(v.data(), 3) + " m", status,
                          "a point inside the delta's workspace");
      }
      nlohmann::json doc;
      doc["theta"] = toJson(theta);
      addLimits(doc, m, {theta(0), theta(1), theta(2)});
      ctx.print(doc);
    };
  });
}

void registerJacobian(CLI::App& app, CliContext& ctx) {
  auto q_text = std::make_shared<std::string>();
  CLI::App* sub = addCommand(
      app, "jacobian",
      "Velocity Jacobians: the delta's J_d (platform velocity [m/s] per shoulder rate [rad/s], "
      "3x3) and the handle's geometric J_h (6x6: rows 1-3 the handle point's linear velocity, "
      "rows 4-6 the handle's angular velocity, base frame).\n"
      "Prints {\"delta\": 3x3, \"handle\": 6x6, \"delta_condition\": cond(J_d), "
      "\"within_limits\", \"outside_limits\"}.");
  sub->add_option("--q", *q_text, kJointsHelp)->required()->type_name("Q1,...,Q6");
  sub->callback([&ctx, q_text] {
    ctx.action = [&ctx, q_text] {
      const Joints j = parseJoints(*q_text, "--q");
      const core::DeviceModel& m = ctx.model();
      core::DeltaState delta;
      checkQ(core::deltaState(m, j.q6.head<3>(), delta), j, "--q");
      core::Mat6 jh;
      checkQ(core::handleJacobian(m, j.q6, jh), j, "--q");
      nlohmann::json doc;
      doc["delta"] = toJson(delta.Jd);
      doc["handle"] = toJson(jh);
      doc["delta_condition"] = delta.cond;
      addLimits(doc, m, j.values);
      ctx.print(doc);
    };
  });
}

void registerDynamics(CLI::App& app, CliContext& ctx) {
  auto q_text = std::make_shared<std::string>();
  auto qd_text = std::make_shared<std::string>();
  CLI::App* sub = addCommand(
      app, "dynamics",
      "Rigid-body dynamics terms of B(q) qdd + C(q,qd) qd + G(q) = tau_m + tau_s(q) + tau_ext.\n"
      "Prints {\"B\": 6x6 [kg*m^2], \"C\": C(q,qd)*qd [N*m], \"G\": gravity torques [N*m] "
      "(springs excluded), \"spring\": tau_s(q) [N*m], \"within_limits\", \"outside_limits\"}.");
  sub->add_option("--q", *q_text, kJointsHelp)->required()->type_name("Q1,...,Q6");
  sub->add_option("--qd", *qd_text,
                  "Joint rates qd1..qd6 [rad/s], comma-separated (a 7th value, the gripper, is "
                  "accepted and ignored)")
      ->required()
      ->type_name("QD1,...,QD6");
  sub->callback([&ctx, q_text, qd_text] {
    ctx.action = [&ctx, q_text, qd_text] {
      const Joints j = parseJoints(*q_text, "--q");
      const Joints jd = parseJoints(*qd_text, "--qd");
      const core::DeviceModel& m = ctx.model();
      core::DynamicsWorkspace ws;
      checkQ(core::computeDynamics(m, j.q6, jd.q6, ws), j, "--q");
      nlohmann::json doc;
      doc["B"] = toJson(ws.terms.B);
      doc["C"] = toJson(ws.terms.Cqd);
      doc["G"] = toJson(ws.terms.G);
      doc["spring"] = toJson(ws.terms.spring);
      addLimits(doc, m, j.values);
      ctx.print(doc);
    };
  });
}

}  // namespace

void registerKinematicsCommands(CLI::App& app, CliContext& ctx) {
  registerFk(app, ctx);
  registerIk(app, ctx);
  registerJacobian(app, ctx);
  registerDynamics(app, ctx);
}

}  // namespace hapticon::cli
