// SPDX-License-Identifier: MIT
// The scenarios that stress self-tuning estimators (`smooth`, `impacts`, `release`, `noisy`),
// each checked against a computation of its own from the recipe of docs/scenarios.md: the tap
// schedule recomputed from its documented rule (SplitMix64 written out here), the wall's
// penetration from the handle's forward kinematics, the free plant's equation of motion, the
// encoder error's statistics.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "alloc_guard.hpp"
#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/simulation/simulation.hpp"

namespace hapticon::core {
namespace {

constexpr double kArcsec = kPi / (180.0 * 3600.0);

// The scenarios' set point: shoulders at 0.35 rad, wrist at zero, gripper at 15°.
Vec7 setPoint() {
  return (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, degToRad(15)).finished();
}

std::vector<SimulationRow> run(const std::string& scenario, double duration, std::uint64_t seed,
                               double rate = 1000.0, SimulationResult* result = nullptr) {
  SimulationSettings s;
  s.scenario = scenario;
  s.duration_s = duration;
  s.seed = seed;
  s.rate_hz = rate;
  s.substeps = substepsForRate(rate);
  std::vector<SimulationRow> rows;
  const SimulationResult r =
      runSimulation(DeviceModel{}, s, [&rows](const SimulationRow& row) { rows.push_back(row); });
  EXPECT_EQ(r.status, KinStatus::Ok) << scenario << " stopped at " << r.failure_time << " s";
  if (result != nullptr) *result = r;
  return rows;
}

// The documented seeding rule: u(seed, stream, index) = top 53 bits of
// SplitMix64(SplitMix64(seed, stream), index), SplitMix64(s, n) = mix(s + golden·(n + 1)).
std::uint64_t splitMix(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
double u01(std::uint64_t seed, std::uint64_t stream, std::uint64_t index) {
  return double(splitMix(splitMix(seed, stream), index) >> 11) * 0x1.0p-53;
}

double rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v)
    s += x * x;
  return v.empty() ? 0.0 : std::sqrt(s / double(v.size()));
}

double homeX() {
  HandlePose home;
  EXPECT_EQ(handleForward(DeviceModel{}, setPoint().head<6>(), home), KinStatus::Ok);
  return home.position.x();
}

// ------------------------------------------------------------------------------------- impacts

struct Tap {
  double start = 0.0, length = 0.0;
};

// docs/scenarios.md, `impacts`: slots of 0.3 s; slot k holds a tap when u(3k) < 0.8, from
// 0.3 k + 0.08 u(3k+1) for 0.10 + 0.05 u(3k+2) s; stream 301.
std::vector<Tap> tapSchedule(std::uint64_t seed, double duration) {
  std::vector<Tap> taps;
  for (std::uint64_t k = 0; 0.3 * double(k) < duration; ++k) {
    if (!(u01(seed, 301, 3 * k) < 0.8)) continue;
    taps.push_back({0.3 * double(k) + 0.08 * u01(seed, 301, 3 * k + 1),
                    0.10 + 0.05 * u01(seed, 301, 3 * k + 2)});
  }
  return taps;
}

struct Contact {
  double begin = 0.0, end = 0.0;  // [s]
  double max_depth = 0.0;         // [m]
};

// Intervals where the true handle point is below the wall plane x = x_home - 10 mm, with
// bounces (gaps shorter than 30 ms) merged into one contact.
std::vector<Contact> contacts(const std::vector<SimulationRow>& rows, std::vector<double>* depth) {
  const DeviceModel m;
  const double wall_x = homeX() - 0.01;
  std::vector<Contact> out;
  bool in = false;
  for (const SimulationRow& r : rows) {
    HandlePose p;
    EXPECT_EQ(handleForward(m, r.q.head<6>(), p), KinStatus::Ok);
    const double d = wall_x - p.position.x();
    if (depth != nullptr) depth->push_back(d);
    if (d > 0.0) {
      if (!in && !out.empty() && r.t - out.back().end < 0.03) {
        in = true;  // a bounce: the same tap
      } else if (!in) {
        out.push_back({r.t, r.t, 0.0});
        in = true;
      }
      out.back().end = r.t;
      out.back().max_depth = std::max(out.back().max_depth, d);
    } else {
      in = false;
    }
  }
  return out;
}

TEST(StressScenarios, ImpactsTapTheWallOnTheSeededScheduleWithBoundedPenetration) {
  const DeviceModel m;
  const std::uint64_t seed = 3;
  const double duration = 10.0;
  const std::vector<SimulationRow> rows = run("impacts", duration, seed);
  ASSERT_EQ(rows.size(), 10000u);
  std::vector<double> depth;
  const std::vector<Contact> hits = contacts(rows, &depth);
  const std::vector<Tap> taps = tapSchedule(seed, duration);

  // Every contact belongs to exactly one scheduled tap (it starts within the tap), and every
  // tap that ends before the recording does produced exactly one contact.
  std::vector<int> per_tap(taps.size(), 0);
  for (const Contact& c : hits) {
    int owners = 0;
    for (std::size_t j = 0; j < taps.size(); ++j) {
      if (c.begin >= taps[j].start && c.begin <= taps[j].start + taps[j].length) {
        ++owners;
        ++per_tap[j];
      }
    }
    EXPECT_EQ(owners, 1) << "contact at " << c.begin << " s";
    // Penetration bounded: the hand's static push k_h (10 mm)/(k_w + k_h) = 1.1 mm plus the
    // impact, v sqrt(m/k_w) = 5.5 mm for a handle of m = 0.3 kg along x at the hand's peak
    // reference speed, v = 20 mm·pi/0.10 s = 0.63 m/s.
    EXPECT_LT(c.max_depth, 6e-3) << "contact at " << c.begin << " s";
    EXPECT_GT(c.max_depth, 2e-4) << "contact at " << c.begin << " s";
    EXPECT_LT(c.end - c.begin, 0.15) << "contact at " << c.begin << " s";
  }
  int complete = 0;
  for (std::size_t j = 0; j < taps.size(); ++j) {
    if (taps[j].start + taps[j].length + 0.05 > duration) continue;
    ++complete;
    EXPECT_EQ(per_tap[j], 1) << "tap at " << taps[j].start << " s";
  }
  EXPECT_GE(complete, 20);  // several taps per second
  EXPECT_LE(complete, 34);

  // The wall's wrench and the acceleration spike in contact: away from the wall the motors
  // command exactly the gravity compensation G(q_m) on joints 1-6; in contact the wall's
  // J^T f adds to it. The handle's acceleration J qdd + Jdot qd peaks at each contact far
  // above its level between taps.
  DynamicsWorkspace ws;
  std::vector<double> quiet_acc;
  std::vector<double> contact_peak(hits.size(), 0.0), contact_wall(hits.size(), 0.0);
  const double wall_x = homeX() - 0.01;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const SimulationRow& r = rows[k];
    HandlePose p, pm;
    Mat6 J;
    Vec6 jdot_qd;
    ASSERT_EQ(handleKinematics(m, r.q.head<6>(), r.qd.head<6>(), p, J, jdot_qd), KinStatus::Ok);
    const double acc = (J * r.qdd.head<6>() + jdot_qd)(0);
    ASSERT_EQ(handleForward(m, r.qm.head<6>(), pm), KinStatus::Ok);
    Vec6 G;
    ASSERT_EQ(computeGravity(m, r.qm.head<6>(), G), KinStatus::Ok);
    const double wall_torque = (r.tau.head<6>() - G).cwiseAbs().maxCoeff();
    if (pm.position.x() > wall_x) {
      ASSERT_LT(wall_torque, 1e-12) << "t = " << r.t;
    }
    bool near_tap = false;
    for (const Tap& tp : taps)
      near_tap = near_tap || (r.t > tp.start - 0.02 && r.t < tp.start + tp.length + 0.1);
    if (!near_tap) quiet_acc.push_back(acc);
    for (std::size_t c = 0; c < hits.size(); ++c) {
      if (r.t >= hits[c].begin && r.t <= hits[c].end) {
        contact_peak[c] = std::max(contact_peak[c], std::abs(acc));
        contact_wall[c] = std::max(contact_wall[c], wall_torque);
      }
    }
  }
  ASSERT_GT(quiet_acc.size(), 500u);
  double quiet_max = 0.0;
  for (double a : quiet_acc)
    quiet_max = std::max(quiet_max, std::abs(a));
  for (std::size_t c = 0; c < hits.size(); ++c) {
    EXPECT_GT(contact_peak[c], 10.0 * quiet_max) << "contact at " << hits[c].begin << " s";
    EXPECT_GT(contact_wall[c], 0.1) << "contact at " << hits[c].begin << " s";
  }
}

// ------------------------------------------------------------------------------------- smooth

struct Motion {
  double qdd_rms = 0.0;    // truth qdd, joints 1-6 [rad/s²]
  double qdd_hz = 0.0;     // RMS frequency of qdd: rms(d qdd/dt) / (2 pi rms(qdd)) [Hz]
  double qd_hz = 0.0;      // RMS frequency of qd: rms(qdd) / (2 pi rms(qd)) [Hz]
  double text_rate = 0.0;  // max |d text/dt| over rows and joints [N·m/s]
};

Motion motionOf(const std::vector<SimulationRow>& rows, double from_s) {
  std::vector<double> qdd, jerk, qd;
  double rate = 0.0;
  for (std::size_t k = 1; k < rows.size(); ++k) {
    if (rows[k].t < from_s) continue;
    const double dt = rows[k].t - rows[k - 1].t;
    for (int i = 0; i < kModelJoints; ++i) {
      qdd.push_back(rows[k].qdd(i));
      qd.push_back(rows[k].qd(i));
      jerk.push_back((rows[k].qdd(i) - rows[k - 1].qdd(i)) / dt);
      rate = std::max(rate, std::abs(rows[k].text(i) - rows[k - 1].text(i)) / dt);
    }
  }
  Motion m;
  m.qdd_rms = rms(qdd);
  m.qdd_hz = rms(jerk) / (2.0 * kPi * rms(qdd));
  m.qd_hz = rms(qdd) / (2.0 * kPi * rms(qd));
  m.text_rate = rate;
  return m;
}

TEST(StressScenarios, SmoothMovesSlowlyWithALowBandwidthWrench) {
  const DeviceModel m;
  SimulationResult r;
  const std::vector<SimulationRow> smooth = run("smooth", 10.0, 2, 1000.0, &r);
  const std::vector<SimulationRow> op = run("operator", 10.0, 2);
  ASSERT_EQ(smooth.size(), 10000u);
  const Motion s = motionOf(smooth, 0.0), o = motionOf(op, 0.0);
  // The true acceleration is small and slow: far below operator's (0.1-5 Hz hand, floor
  // contacts), its RMS frequency near the hand's 0.05-0.8 Hz band (the hand-handle resonance
  // near 5 Hz is barely excited), the velocity's lower still.
  EXPECT_LT(s.qdd_rms, 0.1 * o.qdd_rms) << s.qdd_rms << " vs " << o.qdd_rms << " rad/s²";
  EXPECT_LT(s.qdd_hz, 1.5) << "Hz";
  EXPECT_LT(s.qd_hz, 0.8) << "Hz";
  EXPECT_GT(o.qdd_hz, 3.0 * s.qdd_hz) << "Hz";
  // The external torque changes slowly: no taps, no floor, no step at the start.
  EXPECT_LT(s.text_rate, 0.05 * o.text_rate) << s.text_rate << " vs " << o.text_rate;
  EXPECT_LT(s.text_rate, 0.5) << "N*m/s";
  EXPECT_TRUE(smooth.front().text.isZero(0.0));  // the fade-in: the hand takes hold from zero
  // Gentle motion over the workspace: every joint of the model travels, within its limits.
  for (int i = 0; i < kModelJoints; ++i) {
    EXPECT_GT(r.q_max(i) - r.q_min(i), 0.2) << "joint " << i + 1;
    EXPECT_GT(r.q_min(i), m.limits.lower(i)) << "joint " << i + 1;
    EXPECT_LT(r.q_max(i), m.limits.upper(i)) << "joint " << i + 1;
  }
}

// ------------------------------------------------------------------------------------ release

TEST(StressScenarios, ReleaseDropsTheExternalTorqueToZeroAtFiveSeconds) {
  const DeviceModel m;
  const std::vector<SimulationRow> rows = run("release", 10.0, 4);
  ASSERT_EQ(rows.size(), 10000u);
  DynamicsWorkspace ws;
  int held_rows = 0, held_nonzero = 0;
  double worst_residual = 0.0;
  std::vector<double> qd_held, qd_after, qd_last;
  for (const SimulationRow& r : rows) {
    // The reference has no friction and its springs disabled, and the joints stay inside their
    // limits, so B qdd + C qd + G - tau_m is the external torque acting on the plant: the hand
    // before the release, nothing after.
    ASSERT_TRUE((r.q.head<6>().array() > m.limits.lower.head<6>().array()).all());
    ASSERT_TRUE((r.q.head<6>().array() < m.limits.upper.head<6>().array()).all());
    ASSERT_EQ(computeDynamics(m, r.q.head<6>(), r.qd.head<6>(), ws), KinStatus::Ok);
    const Vec6 external =
        ws.terms.B * r.qdd.head<6>() + ws.terms.Cqd + ws.terms.G - r.tau.head<6>();
    worst_residual = std::max(worst_residual, (external - r.text).cwiseAbs().maxCoeff());
    if (r.t < 5.0) {
      ++held_rows;
      held_nonzero += r.text.cwiseAbs().maxCoeff() > 1e-3 ? 1 : 0;
    } else {
      ASSERT_TRUE(r.text.isZero(0.0)) << "t = " << r.t;
      ASSERT_LT(external.cwiseAbs().maxCoeff(), 1e-12) << "t = " << r.t;
      // The gripper is let go as well: J_g qdd7 = tau7 while it is inside its range.
      if (r.q(6) > m.limits.lower(6) && r.q(6) < m.limits.upper(6)) {
        ASSERT_NEAR(m.inertia.gripper_inertia * r.qdd(6), r.tau(6), 1e-15) << "t = " << r.t;
      }
    }
    for (int i = 0; i < kModelJoints; ++i) {
      if (r.t >= 3.0 && r.t < 5.0) qd_held.push_back(r.qd(i));
      if (r.t >= 5.0 && r.t < 5.5) qd_after.push_back(r.qd(i));
      if (r.t >= 9.0) qd_last.push_back(r.qd(i));
    }
  }
  EXPECT_LT(worst_residual, 1e-9) << "N*m";
  EXPECT_EQ(held_rows, 5000);
  EXPECT_GT(held_nonzero, 4950);  // the hand acts on the handle (almost) all the time
  // The character changes: the handle springs back toward the set point when let go, then
  // rings down on the lightly damped spring.
  EXPECT_GT(rms(qd_after), rms(qd_held));
  EXPECT_LT(rms(qd_last), 0.2 * rms(qd_held));
}

// -------------------------------------------------------------------------------------- noisy

TEST(StressScenarios, NoisyHasThePapersNoiseOnJointsOneToSix) {
  const DeviceModel m;
  const std::vector<SimulationRow> rows = run("noisy", 10.0, 5);
  ASSERT_EQ(rows.size(), 10000u);
  Vec7 sum = Vec7::Zero(), sum2 = Vec7::Zero();
  double cross = 0.0;  // joints 1 and 2: independent noise
  const double lsb = 2.0 * kPi / std::ldexp(1.0, m.encoders.bits_per_turn);
  for (const SimulationRow& r : rows) {
    const Vec7 e = r.qm - r.q;
    sum += e;
    sum2 += e.cwiseProduct(e);
    cross += e(0) * e(1);
    // The gripper keeps the description's encoder: accuracy error and quantisation only.
    ASSERT_LE(std::abs(e(6)), 150.0 * kArcsec + 0.5 * lsb + 1e-15) << "t = " << r.t;
  }
  const double n = double(rows.size());
  for (int i = 0; i < kModelJoints; ++i) {
    const double mean = sum(i) / n;
    // Sampling spread of the mean 0.1/sqrt(n) = 1 mrad and of the std 0.1/sqrt(2n) = 0.7 mrad;
    // the encoder's own error (<= 0.73 mrad) sits on top.
    EXPECT_NEAR(mean, 0.0, 5e-3) << "joint " << i + 1;
    EXPECT_NEAR(std::sqrt(sum2(i) / n - mean * mean), 0.1, 3e-3) << "joint " << i + 1;
  }
  EXPECT_LT(std::abs(cross / n) / (0.1 * 0.1), 0.05);
  // The operator's hand motion: true accelerations of the same size as operator's with the
  // same seed (the same hand, without the floor).
  const Motion s = motionOf(rows, 0.0);
  const Motion o = motionOf(run("operator", 10.0, 5), 0.0);
  EXPECT_GT(s.qdd_rms, 0.5 * o.qdd_rms) << s.qdd_rms << " vs " << o.qdd_rms;
  EXPECT_LT(s.qdd_rms, 2.0 * o.qdd_rms) << s.qdd_rms << " vs " << o.qdd_rms;
}

// ------------------------------------------------------------------------- all four scenarios

struct RateCase {
  const char* scenario;
  double rate;
};

class StressScenarioRates : public ::testing::TestWithParam<RateCase> {};

// 10 s at 1 kHz and at 4 kHz (3 sub-steps, RK4 at 12 kHz) without a failure, finite, inside
// the joint limits of the model; `impacts` taps the wall on the same schedule at both rates.
TEST_P(StressScenarioRates, RunsTenSecondsInsideTheLimits) {
  const DeviceModel m;
  const RateCase c = GetParam();
  SimulationResult r;
  const std::vector<SimulationRow> rows = run(c.scenario, 10.0, 6, c.rate, &r);
  ASSERT_EQ(r.status, KinStatus::Ok);
  ASSERT_EQ(rows.size(), static_cast<std::size_t>(std::lround(10.0 * c.rate)));
  for (const SimulationRow& row : rows) {
    ASSERT_TRUE(row.qm.allFinite() && row.tau.allFinite() && row.qdd.allFinite() &&
                row.text.allFinite())
        << "t = " << row.t;
  }
  for (int i = 0; i < kModelJoints; ++i) {
    EXPECT_GT(r.q_min(i), m.limits.lower(i)) << "joint " << i + 1;
    EXPECT_LT(r.q_max(i), m.limits.upper(i)) << "joint " << i + 1;
  }
  if (std::string(c.scenario) == "impacts") {
    const std::vector<Contact> hits = contacts(rows, nullptr);
    int complete = 0;
    for (const Tap& tp : tapSchedule(6, 10.0))
      complete += tp.start + tp.length + 0.05 <= 10.0 ? 1 : 0;
    EXPECT_GE(int(hits.size()), complete);
    EXPECT_LE(int(hits.size()), complete + 1);  // a last tap cut by the end of the recording
    for (const Contact& h : hits)
      EXPECT_LT(h.max_depth, 6e-3) << "contact at " << h.begin << " s";
  }
}

INSTANTIATE_TEST_SUITE_P(Rates, StressScenarioRates,
                         ::testing::Values(RateCase{"smooth", 1000.0}, RateCase{"smooth", 4000.0},
                                           RateCase{"impacts", 1000.0}, RateCase{"impacts", 4000.0},
                                           RateCase{"release", 1000.0}, RateCase{"release", 4000.0},
                                           RateCase{"noisy", 1000.0}, RateCase{"noisy", 4000.0}),
                         [](const ::testing::TestParamInfo<RateCase>& p) {
                           return std::string(p.param.scenario) + "_" +
                                  std::to_string(static_cast<int>(p.param.rate));
                         });

TEST(StressScenarios, SameSeedSameBytesDifferentSeedDifferentRun) {
  const auto dir = std::filesystem::temp_directory_path();
  auto csv = [&](const std::string& name, std::uint64_t seed) {
    const std::string file = (dir / ("hapticon_stress_" + name + ".csv")).string();
    {
      CsvWriter w(file, simulationCsvColumns());
      for (const SimulationRow& r : run(name, 0.6, seed))
        w.writeRow(r);
      w.close();
    }
    std::ifstream in(file, std::ios::binary);
    std::string bytes(std::istreambuf_iterator<char>(in), {});
    std::filesystem::remove(file);
    return bytes;
  };
  for (const char* name : {"smooth", "impacts", "release", "noisy"}) {
    const std::string a = csv(name, 21), b = csv(name, 21), c = csv(name, 22);
    EXPECT_GT(a.size(), 100000u) << name;
    EXPECT_EQ(a, b) << name;
    EXPECT_NE(a, c) << name;
  }
}

// The scenarios run inside the simulated device's cycle: wrench, gripper torque, controller
// and encoder allocate nothing once set up.
TEST(StressScenarios, StepsWithoutAllocating) {
  const DeviceModel m;
  for (const char* name : {"smooth", "impacts", "release", "noisy"}) {
    std::unique_ptr<Scenario> sc = makeScenario(name, 1);
    PlantOptions o = sc->plantOptions();
    o.substeps = 10;
    PlantSimulator sim(m, o);
    EncoderModel enc(m, 1);
    sc->configureEncoder(enc);
    sc->setControlPeriod(1e-3);
    sim.reset(sc->initialState(m));
    Vec7 tau = sc->controllerTorque(m, 0.0, enc.measure(sim.state().q));
    sim.step(tau, 1e-3, sc.get());
    test::AllocationGuard guard;
    for (int k = 1; k < 300; ++k) {
      tau = sc->controllerTorque(m, k * 1e-3, enc.measure(sim.state().q));
      (void)sim.truth(tau, sc.get());
      sim.step(tau, 1e-3, sc.get());
    }
    EXPECT_EQ(guard.count(), 0) << name;
    EXPECT_EQ(sim.status(), KinStatus::Ok) << name;
  }
}

}  // namespace
}  // namespace hapticon::core
