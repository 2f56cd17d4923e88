// SPDX-License-Identifier: MIT
// The Model panel's logic, without widgets: joint angles to poses through hapticon::core,
// joint limits, out-of-reach configurations, Euler angles, description loading.
#include <gtest/gtest.h>

#include <QSignalSpy>
#include <QTemporaryDir>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/ui/session/device_session.hpp"
#include "hapticon/ui/model/model_view_model.hpp"
#include "matrix_compare.hpp"
#include "qt_app.hpp"

namespace hapticon::ui {
namespace {

using core::Mat3;
using core::Vec3;
using core::Vec6;
using core::Vec7;
using test::matricesNear;

std::string referencePath() {
  return std::string(HAPTICON_TEST_RESOURCE_DIR) + "/devices/reference.json";
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "reference.json no longer contains " << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The reference device with the delta joints free over -180..180 deg, which admits
// configurations where the forearms cannot close the delta.
core::DeviceModel wideLimitsDevice() {
  std::string text = readFile(referencePath());
  text = replaced(text, "\"lower_deg\": [-45, -45, -45,", "\"lower_deg\": [-180, -180, -180,");
  text = replaced(text, "\"upper_deg\": [90, 90, 90,", "\"upper_deg\": [180, 180, 180,");
  return core::parseDeviceModel(text, "wide-limits.json");
}

Vec7 degrees(double a, double b, double c, double d, double e, double f, double g) {
  return (Vec7() << a, b, c, d, e, f, g).finished() * (core::kPi / 180.0);
}

TEST(ModelViewModel, HomeIsTheDocumentedPose) {
  ModelViewModel vm(core::referenceDevice());
  const MechanismPose& pose = vm.pose();
  ASSERT_EQ(pose.status, core::KinStatus::Ok);
  // docs/device-model.md: p = (0, 0, 0.131718) m, handle = p + (0, 0.042, 0.1165) m.
  EXPECT_TRUE(matricesNear(pose.platform, Vec3(0.0, 0.0, 0.131718), 1e-6));
  EXPECT_TRUE(matricesNear(pose.handle, Vec3(0.0, 0.042, 0.248218), 1e-6));
  EXPECT_TRUE(matricesNear(pose.handle_rotation, Mat3::Identity(), 1e-12));
  EXPECT_TRUE(pose.delta_valid);
  EXPECT_TRUE(pose.elbows_valid);
  EXPECT_TRUE(pose.reason.empty());
}

TEST(ModelViewModel, SliderAnglesMapToCorePoses) {
  ModelViewModel vm(core::referenceDevice());
  const std::array<Vec7, 4> cases{
      degrees(10, -20, 35, 30, -40, 60, 12), degrees(-45, 90, 0, -90, 89, -90, 30),
      degrees(60, 60, 60, 45, 0, 0, 0), degrees(-30, 5, 80, 0, 45, 15, 5)};
  for (const Vec7& q : cases) {
    for (int i = 0; i < 7; ++i)
      vm.setJointDegrees(i, q(i) * 180.0 / core::kPi);
    const MechanismPose& pose = vm.pose();
    ASSERT_EQ(pose.status, core::KinStatus::Ok);

    core::HandlePose expected;
    ASSERT_EQ(core::handleForward(vm.model(), q.head<6>(), expected), core::KinStatus::Ok);
    EXPECT_TRUE(matricesNear(pose.handle, expected.position, 1e-12));
    EXPECT_TRUE(matricesNear(pose.platform, expected.platform, 1e-12));
    EXPECT_TRUE(matricesNear(pose.handle_rotation, expected.rotation, 1e-12));
    core::Singularity sing;
    ASSERT_EQ(core::deltaSingularity(vm.model(), q.head<3>(), sing), core::KinStatus::Ok);
    EXPECT_DOUBLE_EQ(pose.cond_jd, sing.cond_jd);
    EXPECT_DOUBLE_EQ(pose.cond_jx, sing.cond_jx);
    EXPECT_DOUBLE_EQ(pose.gripper, q(6));
    // The handle orientation is Rz(q4) Ry(q5) Rx(q6), so its z-y-x Euler angles are q4..q6.
    EXPECT_TRUE(matricesNear(pose.euler_zyx, Vec3(q.segment<3>(3)), 1e-9));

    // Drawing points: forearms close (|C_i - E_i| = L), upper arms have length l, and the wrist
    // chain ends at core's handle point.
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR((pose.attach[i] - pose.elbow[i]).norm(), vm.model().delta.forearm, 1e-9);
      EXPECT_NEAR((pose.elbow[i] - pose.shoulder[i]).norm(), vm.model().delta.upper_arm, 1e-12);
    }
    EXPECT_NEAR((pose.joint5 - pose.platform).norm(), vm.model().wrist.t5.norm(), 1e-12);
    EXPECT_NEAR((pose.joint6 - pose.joint5).norm(), vm.model().wrist.t6.norm(), 1e-12);
    EXPECT_TRUE(matricesNear(pose.joint6 + expected.rotation * vm.model().wrist.th,
                             expected.position, 1e-12));
  }
}

TEST(ModelViewModel, JointsAreClampedToTheLimits) {
  ModelViewModel vm(core::referenceDevice());
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(0, 120.0), 90.0);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(1, -100.0), -45.0);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(4, -91.0), -90.0);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(6, 45.0), 30.0);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(6, -1.0), 0.0);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(2, 12.5), 12.5);
  EXPECT_DOUBLE_EQ(vm.setJointDegrees(3, std::nan("")), 0.0);
  for (int i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(vm.lowerDegrees(i), vm.model().limits.lower(i) * 180.0 / core::kPi);
    EXPECT_DOUBLE_EQ(vm.upperDegrees(i), vm.model().limits.upper(i) * 180.0 / core::kPi);
  }
  vm.home();
  EXPECT_TRUE(vm.joints().isZero());
}

TEST(ModelViewModel, ConfigurationOutOfReachIsReportedNotDrawn) {
  ModelViewModel vm(wideLimitsDevice());
  const Vec7 q = degrees(-150, -90, 60, 0, 0, 0, 0);
  vm.setJoints(q);
  // Independent check: core cannot close the delta here.
  Vec3 p;
  ASSERT_EQ(core::deltaForward(vm.model(), q.head<3>(), p), core::KinStatus::NoIntersection);

  const MechanismPose& pose = vm.pose();
  EXPECT_EQ(pose.status, core::KinStatus::NoIntersection);
  EXPECT_FALSE(pose.reason.empty());
  EXPECT_FALSE(pose.delta_valid);
  EXPECT_TRUE(pose.elbows_valid);
  // The upper arms are still drawn; each elbow equals core's elbow for the same shoulder angle
  // in a configuration that closes (an elbow depends on its own joint only).
  const std::array<Vec3, 3> closing{Vec3(q(0), 0, 0), Vec3(0, q(1), 0), Vec3(0, 0, q(2))};
  for (int i = 0; i < 3; ++i) {
    core::DeltaState state;
    ASSERT_EQ(core::deltaState(vm.model(), closing[i], state), core::KinStatus::Ok);
    EXPECT_TRUE(matricesNear(pose.elbow[i], Vec3(state.elbow.col(i)), 1e-12)) << "arm " << i;
  }
  // Back to a reachable configuration.
  vm.home();
  EXPECT_EQ(vm.pose().status, core::KinStatus::Ok);
  EXPECT_TRUE(vm.pose().delta_valid);
}

TEST(ModelViewModel, SceneBoundsCoverTheDrawing) {
  ModelViewModel vm(core::referenceDevice());
  vm.setJoints(degrees(0, 0, 0, 90, -60, 45, 0));
  const SceneBounds& b = vm.sceneBounds();
  const MechanismPose& pose = vm.pose();
  for (const Vec3& point : {pose.handle, pose.joint5, pose.joint6, pose.platform, pose.elbow[0],
                            pose.elbow[1], pose.elbow[2], pose.shoulder[0]}) {
    EXPECT_TRUE((point.array() >= b.min.array() - 1e-12).all() &&
                (point.array() <= b.max.array() + 1e-12).all());
  }
  // The box always holds the base circle.
  EXPECT_LE(b.min.x(), -vm.model().delta.base_radius);
  EXPECT_GE(b.max.y(), vm.model().delta.base_radius);
}

TEST(EulerZyx, RecoversTheAnglesOfAComposedRotation) {
  for (double a : {-2.5, -0.3, 0.0, 1.1, 3.0}) {
    for (double b : {-1.4, -0.2, 0.0, 0.7, 1.5}) {
      for (double c : {-3.0, -0.9, 0.0, 0.4, 2.2}) {
        const Mat3 r = core::rotZ(a) * core::rotY(b) * core::rotX(c);
        EXPECT_TRUE(matricesNear(eulerZyx(r), Vec3(a, b, c), 1e-9)) << a << " " << b << " " << c;
      }
    }
  }
  // Gimbal lock: the angles are not unique, but they must rebuild the same rotation.
  const Mat3 locked = core::rotZ(0.5) * core::rotY(core::kPi / 2) * core::rotX(0.2);
  const Vec3 e = eulerZyx(locked);
  EXPECT_TRUE(matricesNear(core::rotZ(e(0)) * core::rotY(e(1)) * core::rotX(e(2)), locked, 1e-9));
}

TEST(DeviceLoading, MissingAndMalformedFilesGiveTheLoaderMessage) {
  const LoadResult missing = loadDeviceDescription("/nonexistent/dir/device.json");
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.error.find("device.json"), std::string::npos) << missing.error;

  QTemporaryDir dir;
  ASSERT_TRUE(dir.isValid());
  const std::string broken = dir.filePath(QStringLiteral("broken.json")).toStdString();
  std::ofstream(broken) << "{ \"format_version\": 1, \"name\": ";
  const LoadResult malformed = loadDeviceDescription(broken);
  EXPECT_FALSE(malformed.ok());
  EXPECT_NE(malformed.error.find("broken.json"), std::string::npos) << malformed.error;
  EXPECT_NE(malformed.error.find("line"), std::string::npos) << malformed.error;

  const std::string negative = dir.filePath(QStringLiteral("negative.json")).toStdString();
  std::ofstream(negative) << replaced(readFile(referencePath()), "\"forearm\": 0.200",
                                      "\"forearm\": -0.2");
  const LoadResult invalid = loadDeviceDescription(negative);
  EXPECT_FALSE(invalid.ok());
  EXPECT_NE(invalid.error.find("/delta/forearm"), std::string::npos) << invalid.error;

  const LoadResult good = loadDeviceDescription(referencePath());
  ASSERT_TRUE(good.ok()) << good.error;
  EXPECT_TRUE(good.error.empty());
}

TEST(DeviceSession, FailedLoadKeepsTheModelAndSignalsNothing) {
  test::qtApp();
  DeviceSession session(core::referenceDevice());
  QSignalSpy changed(&session, &DeviceSession::modelChanged);
  const std::string before = session.model().name;

  QTemporaryDir dir;
  const QString broken = dir.filePath(QStringLiteral("broken.json"));
  std::ofstream(broken.toStdString()) << "not json";
  const QString error = session.load(broken);
  EXPECT_FALSE(error.isEmpty());
  EXPECT_EQ(changed.count(), 0);
  EXPECT_EQ(session.model().name, before);

  EXPECT_TRUE(session.load(QString::fromStdString(referencePath())).isEmpty());
  EXPECT_EQ(changed.count(), 1);
  EXPECT_EQ(session.sourceText().toStdString(), session.model().source);
}

}  // namespace
}  // namespace hapticon::ui
