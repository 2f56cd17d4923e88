// SPDX-License-Identifier: MIT
// Plant simulator, encoder model and scenarios. Every check is against an independent
// computation: energy from dynamics.hpp's body energies, the equation of motion assembled from
// computeDynamics, the paper's wrench evaluated here from eq. (7), finite differences of the
// recorded velocities, and the encoder's bounds derived from its specification.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <string>
#include <vector>

#include "hapticon/core/model/dynamics.hpp"
#include "hapticon/core/model/kinematics.hpp"
#include "hapticon/core/recording/recording_csv.hpp"
#include "hapticon/core/simulation/plant_simulator.hpp"
#include "hapticon/core/simulation/simulation.hpp"
#include "matrix_compare.hpp"

namespace hapticon::core {
namespace {

using test::matricesNear;

constexpr double kArcsec = kPi / (180.0 * 3600.0);

Vec7 setPoint() {
  return (Vec7() << 0.35, 0.35, 0.35, 0.0, 0.0, 0.0, 0.2).finished();
}

PlantOptions conservative(int substeps) {
  PlantOptions o;
  o.substeps = substeps;
  o.friction = false;
  o.springs = false;
  o.end_stops = false;
  return o;
}

// T + V of joints 1-6 plus the gripper's kinetic energy, from dynamics.hpp.
double totalEnergy(const DeviceModel& m, const PlantState& s) {
  DynamicsWorkspace ws;
  const Vec6 q = s.q.head<6>();
  double V = 0.0;
  EXPECT_EQ(potentialEnergy(m, q, V), KinStatus::Ok);
  return kineticEnergy(m, q, s.qd.head<6>(), ws) + V +
         0.5 * m.inertia.gripper_inertia * s.qd(6) * s.qd(6);
}

// Maximum |E(t) - E(0)| over 0.15 s of free motion under gravity, no torque, no wrench.
double energyDrift(int substeps) {
  const DeviceModel m;
  PlantSimulator sim(m, conservative(substeps));
  PlantState s0;
  s0.q = setPoint();
  s0.qd << -2.0, 1.0, 1.0, 2.0, -1.5, 3.0, 2.0;  // thrown upward, falls back under gravity
  sim.reset(s0);
  const double e0 = totalEnergy(m, s0);
  double drift = 0.0;
  for (int k = 0; k < 150; ++k) {
    sim.step(Vec7::Zero(), 1e-3, nullptr);
    EXPECT_EQ(sim.status(), KinStatus::Ok);
    drift = std::max(drift, std::abs(totalEnergy(m, sim.state()) - e0));
  }
  return drift;
}

TEST(PlantSimulator, ConservesEnergyWithFourthOrderDrift) {
  const double e_ref = [] {
    PlantState s;
    s.q = setPoint();
    s.qd << -2.0, 1.0, 1.0, 2.0, -1.5, 3.0, 2.0;
    DynamicsWorkspace ws;
    return kineticEnergy(DeviceModel{}, s.q.head<6>(), s.qd.head<6>(), ws);
  }();
  const double d1 = energyDrift(1);
  const double d2 = energyDrift(2);
  const double d4 = energyDrift(4);
  EXPECT_LT(d4, 1e-7 * e_ref) << "drift " << d4 << " J of kinetic energy " << e_ref << " J";
  // RK4: halving the sub-step divides the drift by about 2^4.
  EXPECT_GT(d1 / d2, 10.0) << d1 << " " << d2;
  EXPECT_LT(d1 / d2, 24.0) << d1 << " " << d2;
  EXPECT_GT(d2 / d4, 10.0) << d2 << " " << d4;
  EXPECT_LT(d2 / d4, 24.0) << d2 << " " << d4;
}

TEST(PlantSimulator, FrictionDissipatesEnergy) {
  DeviceModel m;
  m.gravity.g.setZero();  // no potential: the energy is the kinetic energy only
  m.friction.viscous = Vec7::Constant(2e-3);
  m.friction.coulomb = Vec7::Constant(5e-3);
  m.friction.coulomb(6) = 2e-4;
  PlantOptions o;
  o.end_stops = false;
  o.coulomb_velocity_eps = 0.05;
  PlantSimulator sim(m, o);
  PlantState s0;
  s0.q = setPoint();
  s0.qd << 2.0, -1.0, 1.0, 3.0, -2.0, 2.0, 1.0;
  sim.reset(s0);
  double e_prev = totalEnergy(m, s0);
  const double e0 = e_prev;
  for (int k = 0; k < 300; ++k) {
    sim.step(Vec7::Zero(), 1e-3, nullptr);
    ASSERT_EQ(sim.status(), KinStatus::Ok);
    const double e = totalEnergy(m, sim.state());
    EXPECT_LE(e, e_prev * (1.0 + 1e-12)) << "step " << k;
    e_prev = e;
  }
  EXPECT_LT(e_prev, 0.5 * e0);
  // Without friction the same motion keeps its energy.
  PlantSimulator free_sim(m, [] {
    PlantOptions f;
    f.friction = false;
    f.end_stops = false;
    return f;
  }());
  free_sim.reset(s0);
  for (int k = 0; k < 300; ++k)
    free_sim.step(Vec7::Zero(), 1e-3, nullptr);
  EXPECT_NEAR(totalEnergy(m, free_sim.state()), e0, 1e-6 * e0);
}

TEST(PlantSimulator, EndStopPushesBackAndNeverPulls) {
  DeviceModel m;
  m.gravity.g.setZero();
  PlantOptions o;
  o.friction = false;
  PlantSimulator sim(m, o);
  PlantState s0;
  s0.q = setPoint();
  s0.q(3) = m.limits.upper(3) + 0.05;   // joint 4 pressed 0.05 rad into its upper stop
  s0.q(6) = m.limits.lower(6) - 0.002;  // gripper into its lower stop
  sim.reset(s0);
  double q4_max = s0.q(3);
  for (int k = 0; k < 40; ++k) {
    sim.step(Vec7::Zero(), 1e-3, nullptr);
    ASSERT_EQ(sim.status(), KinStatus::Ok);
    q4_max = std::max(q4_max, sim.state().q(3));
  }
  const PlantState& s = sim.state();
  EXPECT_LE(q4_max, s0.q(3) + 1e-12);    // never pushed further in
  EXPECT_LT(s.q(3), m.limits.upper(3));  // back inside the range...
  EXPECT_LT(s.qd(3), 0.0);               // ...still moving away: the stop did not pull it back
  EXPECT_GT(s.q(6), m.limits.lower(6));
  EXPECT_GT(s.qd(6), 0.0);
  // A joint inside its range feels nothing from the stops.
  PlantSimulator inside(m, o);
  PlantState s1;
  s1.q = setPoint();
  inside.reset(s1);
  const PlantTruth t = inside.truth(Vec7::Zero(), nullptr);
  EXPECT_TRUE(matricesNear(t.qdd, Vec7::Zero(), 1e-12));
}

TEST(PlantSimulator, InvalidConfigurationStopsWithoutNaN) {
  DeviceModel m;
  PlantSimulator sim(m, conservative(10));
  PlantState s0;
  s0.q = setPoint();
  sim.reset(s0);
  // Shoulders driven hard upward with no end stops: the delta is pulled apart until its
  // forearms can no longer close.
  Vec7 tau = Vec7::Zero();
  tau.head<3>().setConstant(2.0);
  int k = 0;
  for (; k < 2000 && sim.status() == KinStatus::Ok; ++k)
    sim.step(tau, 1e-3, nullptr);
  ASSERT_NE(sim.status(), KinStatus::Ok) << "still valid after " << k << " steps";
  const PlantState last = sim.state();
  EXPECT_TRUE(last.q.allFinite());
  EXPECT_TRUE(last.qd.allFinite());
  EXPECT_GT(sim.failureTime(), 0.0);
  EXPECT_DOUBLE_EQ(last.t, sim.failureTime());
  // The last valid state is valid.
  DynamicsWorkspace ws;
  Vec6 qdd;
  EXPECT_EQ(forwardDynamics(m, last.q.head<6>(), last.qd.head<6>(), tau.head<6>(), ws, qdd),
            KinStatus::Ok);
  // Further steps change nothing; reset() clears the status.
  sim.step(tau, 1e-3, nullptr);
  EXPECT_EQ(sim.state().t, last.t);
  EXPECT_TRUE(matricesNear(sim.state().q, last.q, 0.0));
  sim.reset(s0);
  EXPECT_EQ(sim.status(), KinStatus::Ok);
  // A NaN torque is refused the same way.
  Vec7 bad = Vec7::Zero();
  bad(2) = std::nan("");
  sim.step(bad, 1e-3, nullptr);
  EXPECT_EQ(sim.status(), KinStatus::NotFinite);
  EXPECT_TRUE(sim.state().q.allFinite());
}

// A world with the paper's wrench and nothing else, for open-loop checks.
class PaperWrenchOnly final : public Scenario {
 public:
  std::string_view name() const override { return "test-wrench"; }
  std::string_view description() const override { return "eq. (7) wrench only"; }
  PlantState initialState(const DeviceModel&) const override { return {}; }
  Vec6 externalWrench(const DeviceModel&, const PlantState& s) override {
    const double t = s.t;
    Vec6 w;
    w << 10.0 * std::sin(5.0 * t) * std::cos(3.0 * t), 3.0 * std::sin(10.0 * t), 4.0 * std::cos(t),
        1.1 * std::sin(7.0 * t), 2.4 * std::cos(4.0 * t), 2.0;
    return w * 0.05;  // scaled so the device stays in its workspace without a controller
  }
  Vec7 controllerTorque(const DeviceModel&, double, const Vec7&) override { return Vec7::Zero(); }
  void configureEncoder(EncoderModel&) const override {}
};

// Max over rows of |central difference of qd - qdd| at control period T, constant torque.
double finiteDifferenceError(double T) {
  const DeviceModel m;
  PlantSimulator sim(m, conservative(8));
  PaperWrenchOnly world;
  PlantState s0;
  s0.q = setPoint();
  sim.reset(s0);
  Vec6 G;
  EXPECT_EQ(computeGravity(m, s0.q.head<6>(), G), KinStatus::Ok);
  Vec7 tau = Vec7::Zero();
  tau.head<6>() = G;  // constant torque: the motion is smooth across control steps
  const int n = static_cast<int>(std::lround(0.2 / T));
  std::vector<PlantTruth> rows;
  for (int k = 0; k <= n; ++k) {
    rows.push_back(sim.truth(tau, &world));
    sim.step(tau, T, &world);
  }
  double err = 0.0;
  for (int k = 1; k < n; ++k) {
    const Vec7 fd =
        (rows[std::size_t(k + 1)].state.qd - rows[std::size_t(k - 1)].state.qd) / (2 * T);
    err = std::max(err, (fd - rows[std::size_t(k)].qdd).cwiseAbs().maxCoeff());
  }
  return err;
}

TEST(PlantSimulator, AccelerationMatchesCentralDifferenceToSecondOrder) {
  const double e1 = finiteDifferenceError(2e-3);
  const double e2 = finiteDifferenceError(1e-3);
  EXPECT_LT(e2, 0.05) << "rad/s^2";
  const double ratio = e1 / e2;
  EXPECT_GT(ratio, 3.3) << e1 << " " << e2;
  EXPECT_LT(ratio, 4.8) << e1 << " " << e2;
}

std::vector<SimulationRow> simulate(const std::string& scenario, double duration,
                                    std::uint64_t seed, SimulationResult* result = nullptr) {
  SimulationSettings s;
  s.scenario = scenario;
  s.duration_s = duration;
  s.seed = seed;
  std::vector<SimulationRow> rows;
  const SimulationResult r =
      runSimulation(DeviceModel{}, s, [&rows](const SimulationRow& row) { rows.push_back(row); });
  EXPECT_EQ(r.status, KinStatus::Ok);
  EXPECT_EQ(r.rows, rows.size());
  if (result != nullptr) *result = r;
  return rows;
}

TEST(Scenarios, PaperTruthSatisfiesTheEquationOfMotionAtEveryRow) {
  const DeviceModel m;
  const std::vector<SimulationRow> rows = simulate("paper", 1.5, 11);
  ASSERT_EQ(rows.size(), 1500u);
  DynamicsWorkspace ws;
  double worst = 0.0;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const SimulationRow& r = rows[k];
    ASSERT_DOUBLE_EQ(r.t, static_cast<double>(k) * 1e-3);
    // tau_ext = J_h^T w(t) with w from eq. (7), evaluated here.
    const double t = r.t;
    Vec6 w;
    w << 10.0 * std::sin(5.0 * t) * std::cos(3.0 * t), 3.0 * std::sin(10.0 * t), 4.0 * std::cos(t),
        1.1 * std::sin(7.0 * t), 2.4 * std::cos(4.0 * t), 2.0;
    Vec6 text;
    ASSERT_EQ(wrenchToJointTorques(m, r.q.head<6>(), w, text), KinStatus::Ok);
    ASSERT_TRUE(matricesNear(r.text, text, 1e-12, 1e-12)) << "row " << k;
    // B qdd + C qd + G = tau_m + tau_ext.
    ASSERT_EQ(computeDynamics(m, r.q.head<6>(), r.qd.head<6>(), ws), KinStatus::Ok);
    const Vec6 lhs = ws.terms.B * r.qdd.head<6>() + ws.terms.Cqd + ws.terms.G;
    const Vec6 rhs = r.tau.head<6>() + text;
    const double scale = 1.0 + rhs.cwiseAbs().maxCoeff();
    worst = std::max(worst, (lhs - rhs).cwiseAbs().maxCoeff() / scale);
    // The gripper: J_g qdd7 = tau7.
    ASSERT_NEAR(m.inertia.gripper_inertia * r.qdd(6), r.tau(6), 1e-12 * (1.0 + std::abs(r.tau(6))));
    // sigma = 0.1 rad Gaussian noise and nothing else on the measurement.
  }
  EXPECT_LT(worst, 1e-12);
  // Measurement error statistics: zero mean, sigma 0.1 rad.
  double sum = 0.0, sum2 = 0.0;
  for (const SimulationRow& r : rows) {
    const Vec7 e = r.qm - r.q;
    sum += e.sum();
    sum2 += e.squaredNorm();
  }
  const double n = 7.0 * static_cast<double>(rows.size());
  EXPECT_NEAR(sum / n, 0.0, 0.005);
  EXPECT_NEAR(std::sqrt(sum2 / n - (sum / n) * (sum / n)), 0.1, 0.003);
}

TEST(Scenarios, PaperStaysWithinTheJointLimitsFor20s) {
  const DeviceModel m;
  SimulationResult r;
  const std::vector<SimulationRow> rows = simulate("paper", 20.0, 5, &r);
  ASSERT_EQ(rows.size(), 20000u);
  for (int i = 0; i < kAllJoints; ++i) {
    EXPECT_GT(r.q_min(i), m.limits.lower(i)) << "joint " << i + 1;
    EXPECT_LT(r.q_max(i), m.limits.upper(i)) << "joint " << i + 1;
    // The wrench really moves every joint of the model (not a frozen device).
    if (i < kModelJoints) {
      EXPECT_GT(r.q_max(i) - r.q_min(i), 0.05) << "joint " << i + 1;
    }
  }
  // Independent of the runner's own range bookkeeping.
  for (const SimulationRow& row : rows) {
    ASSERT_TRUE((row.q.array() > m.limits.lower.array()).all()) << "t = " << row.t;
    ASSERT_TRUE((row.q.array() < m.limits.upper.array()).all()) << "t = " << row.t;
  }
}

TEST(Scenarios, SameSeedSameBytesDifferentSeedDifferentNoise) {
  const auto dir = std::filesystem::temp_directory_path();
  auto write = [&](std::uint64_t seed, const std::string& file) {
    CsvWriter w((dir / file).string(), simulationCsvColumns());
    for (const SimulationRow& r : simulate("paper", 0.3, seed))
      w.writeRow(r);
    w.close();
    std::ifstream in(dir / file, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const std::string a = write(42, "hapticon_sim_det_a.csv");
  const std::string b = write(42, "hapticon_sim_det_b.csv");
  const std::string c = write(43, "hapticon_sim_det_c.csv");
  EXPECT_GT(a.size(), 10000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  const auto ra = simulate("operator", 0.2, 1);
  const auto rb = simulate("operator", 0.2, 2);
  // Different hand motion and encoder error shapes: every row but the first differs.
  EXPECT_NE(ra.back().q, rb.back().q);
  EXPECT_NE(ra.front().qm, rb.front().qm);
  for (const char* f :
       {"hapticon_sim_det_a.csv", "hapticon_sim_det_b.csv", "hapticon_sim_det_c.csv"})
    std::filesystem::remove(dir / f);
}

TEST(Scenarios, OperatorTouchesAndLeavesTheWallAndSqueezesTheGripper) {
  const DeviceModel m;
  const std::vector<SimulationRow> rows = simulate("operator", 6.0, 3);
  HandlePose home;
  ASSERT_EQ(handleForward(m, setPoint().head<6>(), home), KinStatus::Ok);
  const double floor_x = home.position.x() - 0.01;
  int in_contact = 0, transitions = 0, gripper_at_stop = 0;
  bool prev = false;
  const double lsb = 2.0 * kPi / std::ldexp(1.0, m.encoders.bits_per_turn);
  double max_peak_qdd = 0.0;
  for (const SimulationRow& r : rows) {
    HandlePose p;
    ASSERT_EQ(handleForward(m, r.q.head<6>(), p), KinStatus::Ok);
    const bool contact = p.position.x() < floor_x;
    in_contact += contact ? 1 : 0;
    transitions += (contact != prev) ? 1 : 0;
    prev = contact;
    gripper_at_stop += r.q(6) < m.limits.lower(6) ? 1 : 0;
    max_peak_qdd = std::max(max_peak_qdd, r.qdd.head<3>().cwiseAbs().maxCoeff());
    // Realistic encoders: |qm - q| <= 150" + LSB/2 on every joint.
    ASSERT_LE((r.qm - r.q).cwiseAbs().maxCoeff(), 150.0 * kArcsec + 0.5 * lsb + 1e-15);
    ASSERT_TRUE((r.q.head<6>().array() > m.limits.lower.head<6>().array()).all());
    ASSERT_TRUE((r.q.head<6>().array() < m.limits.upper.head<6>().array()).all());
  }
  const double fraction = double(in_contact) / double(rows.size());
  EXPECT_GT(fraction, 0.05);
  EXPECT_LT(fraction, 0.8);
  EXPECT_GE(transitions, 4);  // touched and left at least twice
  EXPECT_GT(gripper_at_stop, 0);
  // Readings are quantised: multiples of the LSB.
  for (std::size_t k = 0; k < rows.size(); k += 97) {
    for (int i = 0; i < kAllJoints; ++i) {
      const double c = rows[k].qm(i) / lsb;
      ASSERT_NEAR(c, std::round(c), 1e-6);
    }
  }
}

TEST(Scenarios, StaticHoldsStill) {
  const DeviceModel m;
  const std::vector<SimulationRow> rows = simulate("static", 2.0, 9);
  for (const SimulationRow& r : rows) {
    ASSERT_LT((r.q - setPoint()).head<6>().cwiseAbs().maxCoeff(), 2e-3);
    ASSERT_LT(r.qd.cwiseAbs().maxCoeff(), 2e-2);
    ASSERT_TRUE(r.text.isZero(0.0));
  }
}

TEST(PlantSimulator, SubStepsForRateKeepTheSubStepRate) {
  EXPECT_EQ(substepsForRate(1000.0), 10);
  EXPECT_EQ(substepsForRate(4000.0), 3);  // 12 kHz: the sub-step stays within 0.1 ms
  EXPECT_EQ(substepsForRate(3000.0), 4);
  EXPECT_EQ(substepsForRate(500.0), 20);
  EXPECT_EQ(substepsForRate(10000.0), 1);
  EXPECT_EQ(substepsForRate(20000.0), 1);
  EXPECT_EQ(substepsForRate(2000.0, 4000.0), 2);
  EXPECT_EQ(substepsForRate(0.0), 1);
  EXPECT_EQ(substepsForRate(std::nan("")), 1);
}

TEST(Scenarios, FactoryNamesAndErrors) {
  EXPECT_EQ(scenarioNames(), (std::vector<std::string>{"paper", "operator", "static", "smooth",
                                                       "impacts", "release", "noisy",
                                                       "push"}));
  for (const std::string& n : scenarioNames()) {
    const auto s = makeScenario(n, 1);
    EXPECT_EQ(s->name(), n);
    EXPECT_FALSE(s->description().empty());
  }
  try {
    makeScenario("papr", 1);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown scenario 'papr'"), std::string::npos);
    EXPECT_NE(
        std::string(e.what()).find("paper, operator, static, smooth, impacts, release, noisy"),
        std::string::npos);
  }
  const PlantOptions po = makeScenario("paper", 1)->plantOptions();
  EXPECT_FALSE(po.friction);
  EXPECT_FALSE(po.springs);
  EXPECT_FALSE(po.end_stops);
  SimulationSettings bad;
  bad.rate_hz = 0.0;
  EXPECT_THROW(checkSimulationSettings(bad), std::invalid_argument);
  bad = {};
  bad.duration_s = 1e-5;
  EXPECT_THROW(checkSimulationSettings(bad), std::invalid_argument);
  bad = {};
  bad.substeps = 0;
  EXPECT_THROW(checkSimulationSettings(bad), std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Encoder model

TEST(EncoderModel, QuantisesToTheLsb) {
  DeviceModel m;
  m.encoders.bits_per_turn = 12;
  EncoderModel enc(m, 1);
  enc.setAccuracyError(false);
  enc.setNoiseStd(0.0);
  const double lsb = 2.0 * kPi / 4096.0;
  std::set<long> counts;
  double prev = -1e9;
  for (int k = 0; k < 20000; ++k) {
    const double q = -0.3 + 0.6 * k / 20000.0;
    const Vec7 y = enc.measure(Vec7::Constant(q));
    for (int i = 0; i < 7; ++i) {
      ASSERT_LE(std::abs(y(i) - q), 0.5 * lsb * (1.0 + 1e-12));
      ASSERT_NEAR(y(i) / lsb, std::round(y(i) / lsb), 1e-9);
    }
    if (y(0) != prev && prev > -1e9) {
      ASSERT_NEAR(y(0) - prev, lsb, 1e-12);  // one count at a time
    }
    prev = y(0);
    counts.insert(std::lround(y(0) / lsb));
  }
  EXPECT_NEAR(double(counts.size()), 0.6 / lsb, 2.0);
}

TEST(EncoderModel, AccuracyErrorIsSmoothBoundedAndNearlyReachesItsBound) {
  const DeviceModel m;  // 19 bit, 150"
  EncoderModel smooth(m, 7);
  smooth.setQuantisation(false);
  EncoderModel full(m, 7);
  const double lsb = 2.0 * kPi / std::ldexp(1.0, 19);
  const double bound = 150.0 * kArcsec;
  Vec7 max_err = Vec7::Zero();
  Vec7 prev_err = Vec7::Zero();
  const int n = 100000;
  for (int k = 0; k <= n; ++k) {
    const double q = -kPi + 2.0 * kPi * k / n;
    const Vec7 qv = Vec7::Constant(q);
    const Vec7 e = smooth.measure(qv) - qv;
    ASSERT_LE(e.cwiseAbs().maxCoeff(), bound);
    ASSERT_LE((full.measure(qv) - qv).cwiseAbs().maxCoeff(), bound + 0.5 * lsb + 1e-15);
    // Smooth: the error changes by at most its slope bound times the spacing.
    if (k > 0) {
      ASSERT_LT((e - prev_err).cwiseAbs().maxCoeff(), 11.0 * bound * 2.0 * kPi / n);
    }
    prev_err = e;
    max_err = max_err.cwiseMax(e.cwiseAbs());
  }
  for (int i = 0; i < 7; ++i)
    EXPECT_GT(max_err(i), 0.95 * bound) << "joint " << i + 1;
  // Different joints get different error shapes.
  const Vec7 e = smooth.measure(Vec7::Constant(0.4)) - Vec7::Constant(0.4);
  EXPECT_NE(e(0), e(1));
}

TEST(EncoderModel, GaussianNoiseIsSeeded) {
  const DeviceModel m;
  auto draw = [&](std::uint64_t seed) {
    EncoderModel enc(m, seed);
    enc.setQuantisation(false);
    enc.setAccuracyError(false);
    enc.setNoiseStd(0.1);
    std::vector<double> v;
    for (int k = 0; k < 4000; ++k) {
      const Vec7 y = enc.measure(Vec7::Zero());
      v.insert(v.end(), y.data(), y.data() + 7);
    }
    return v;
  };
  const std::vector<double> a = draw(5), b = draw(5), c = draw(6);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  double s = 0.0, s2 = 0.0;
  for (double x : a) {
    s += x;
    s2 += x * x;
  }
  const double nn = double(a.size());
  EXPECT_NEAR(s / nn, 0.0, 0.004);
  EXPECT_NEAR(std::sqrt(s2 / nn), 0.1, 0.002);
}

TEST(EncoderModel, PerJointNoiseLeavesQuietJointsExact) {
  const DeviceModel m;
  EncoderModel enc(m, 3);
  enc.setQuantisation(false);
  enc.setAccuracyError(false);
  const Vec7 sigma = (Vec7() << 0.1, 0.1, 0.1, 0.05, 0.05, 0.05, 0.0).finished();
  enc.setNoiseStd(sigma);
  const Vec7 q = (Vec7() << 0.3, 0.2, 0.1, -0.1, 0.2, -0.3, 0.25).finished();
  Vec7 sum = Vec7::Zero(), sum2 = Vec7::Zero();
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    const Vec7 e = enc.measure(q) - q;
    ASSERT_EQ(e(6), 0.0);  // no noise, no quantisation, no accuracy error: the true angle
    sum += e;
    sum2 += e.cwiseProduct(e);
  }
  for (int i = 0; i < 6; ++i) {
    const double mean = sum(i) / n;
    EXPECT_NEAR(mean, 0.0, 4.0 * sigma(i) / std::sqrt(double(n))) << "joint " << i + 1;
    EXPECT_NEAR(std::sqrt(sum2(i) / n - mean * mean), sigma(i), 0.03 * sigma(i))
        << "joint " << i + 1;
  }
  // The scalar setting is the per-joint one with equal entries (the same draws).
  EncoderModel a(m, 9), b(m, 9);
  a.setNoiseStd(0.02);
  b.setNoiseStd(Vec7::Constant(0.02));
  for (int k = 0; k < 100; ++k)
    ASSERT_EQ(a.measure(q), b.measure(q));
}

// ---------------------------------------------------------------------------------------------
// Recording CSV

TEST(RecordingCsv, RoundTripsEveryBit) {
  const auto path =
      (std::filesystem::temp_directory_path() / "hapticon_sim_roundtrip.csv").string();
  const std::vector<SimulationRow> rows = simulate("operator", 0.05, 4);
  {
    CsvWriter w(path, simulationCsvColumns(), 256);  // tiny buffer: many partial writes
    for (const SimulationRow& r : rows)
      w.writeRow(r);
    w.close();
  }
  const Recording rec = Recording::read(path, recordingInputColumns());
  ASSERT_EQ(rec.rows(), rows.size());
  ASSERT_EQ(rec.columns(), simulationCsvColumns());
  EXPECT_TRUE(rec.hasTruth());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const SimulationRow r = rec.simulationRow(k);
    ASSERT_EQ(r.t, rows[k].t);
    ASSERT_EQ(r.qm, rows[k].qm);
    ASSERT_EQ(r.tau, rows[k].tau);
    ASSERT_EQ(r.q, rows[k].q);
    ASSERT_EQ(r.qd, rows[k].qd);
    ASSERT_EQ(r.qdd, rows[k].qdd);
    ASSERT_EQ(r.text, rows[k].text);
  }
  EXPECT_EQ(rec.values("qm3")[7], rows[7].qm(2));
  std::ifstream in(path);
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header,
            "t,qm1,qm2,qm3,qm4,qm5,qm6,qm7,tau1,tau2,tau3,tau4,tau5,tau6,tau7,q1,q2,q3,q4,q5,q6,q7,"
            "qd1,qd2,qd3,qd4,qd5,qd6,qd7,qdd1,qdd2,qdd3,qdd4,qdd5,qdd6,qdd7,text1,text2,text3,"
            "text4,text5,text6");
  std::filesystem::remove(path);
}

std::string parseError(const std::string& text, const std::vector<std::string>& required = {}) {
  try {
    Recording::parse(text, "rec.csv", required);
  } catch (const RecordingCsvError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RecordingCsv, ReaderErrorsNameFileLineAndColumn) {
  EXPECT_EQ(parseError("t,qm1,tau1\n0,1,2\n0.001,abc,3\n"),
            "rec.csv: line 3, column 2 (qm1): expected a number, got 'abc'");
  EXPECT_EQ(parseError("t,qm1\n0,1\n0.001\n"),
            "rec.csv: line 3: got 1 fields, expected 2 (one per header column)");
  EXPECT_EQ(parseError("t,qm1\n0,1,5\n"),
            "rec.csv: line 2: got 3 fields, expected 2 (one per header column)");
  EXPECT_EQ(parseError("t,qm1\n0,1\n", {"t", "tau1", "qm1"}),
            "rec.csv: line 1: missing column(s) tau1 (expected t, tau1, qm1)");
  EXPECT_EQ(parseError(""), "rec.csv: line 1: expected a header line of column names, got none");
  EXPECT_EQ(parseError("t,t\n"), "rec.csv: line 1, column 2: duplicate column name 't'");
  EXPECT_EQ(parseError("t\n1\n\n2\n"),
            "rec.csv: line 3: blank line inside the data (expected one row per line)");
  // Trailing blank lines, CRLF line ends, nan and inf are accepted.
  const Recording r = Recording::parse("t,x\r\n0,nan\r\n1,-inf\r\n\r\n", "ok.csv");
  EXPECT_EQ(r.rows(), 2u);
  EXPECT_TRUE(std::isnan(r.value(0, 1)));
  EXPECT_EQ(r.value(1, 1), -INFINITY);
  try {
    (void)r.column("qm1");
    FAIL();
  } catch (const RecordingCsvError& e) {
    EXPECT_EQ(std::string(e.what()), "ok.csv: line 1: no column 'qm1' (columns: t, x)");
  }
  EXPECT_THROW(Recording::read("/nonexistent/dir/x.csv"), RecordingCsvError);
  EXPECT_THROW(CsvWriter("/nonexistent/dir/x.csv", {"t"}), RecordingCsvError);
}

TEST(RecordingCsv, WriterChecksRowWidth) {
  const auto path = (std::filesystem::temp_directory_path() / "hapticon_sim_width.csv").string();
  CsvWriter w(path, {"t", "a"});
  w.add(1.0);
  EXPECT_THROW(w.endRow(), std::logic_error);
  w.add(2.0);
  w.endRow();
  w.close();
  const Recording r = Recording::read(path);
  ASSERT_EQ(r.rows(), 1u);
  EXPECT_EQ(r.value(0, 1), 2.0);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace hapticon::core
