// SPDX-License-Identifier: MIT
#pragma once
// DdsController: the console's DDS transport (docs/dds.md, "DDS in the console"), the
// Streams tab's "DDS (ROS 2)" group. Two switches, each independent of the other:
//   - publishing: while on and a device is connected, one dds::DdsStatePublisher on one
//     telemetry subscription of the engine publishes rt/hapticon/pose, twist, accel,
//     joint_states and state at the rate asked for (0: every cycle). Like the StreamsController,
//     a new connection starts a new publisher, a disconnection stops it and keeps the last
//     counters on show;
//   - taking commands: one dds::DdsCommandReceiver reads rt/hapticon/wrench_command and posts
//     every accepted command through the console's arbiter (EngineController::commands(), one
//     source named "dds") into whichever engine is connected. It keeps running across connect
//     and disconnect and stops on EngineController::closing().
// Both use the process's DdsDomain of domain() with the loopback configuration (127.0.0.1 only,
// multicast off): the console offers no other. The domain can change only while both are off.
//
// Without DDS in the build (HAPTICON_WITH_DDS off), built() is false and every switch answers
// with kNotBuilt; the header is the same both ways.
//
// Threads: GUI thread only. The publisher and the receiver run threads of their own; the
// engine's worker only publishes telemetry.

#include <QObject>
#include <QString>
#include <QTimer>
#include <cstdint>
#include <memory>
#include <string>

#include "hapticon/stream/command_receiver.hpp"

namespace hapticon::ui {

class EngineController;

// What the state publisher shows (of the current connection, else of the last one).
struct DdsPublishView {
  std::string domain;  // "dds domain 0 (loopback 127.0.0.1)", "" before the first publisher
  double rate_hz = 0.0;
  std::uint64_t published = 0;
  std::uint64_t failed = 0;
  std::uint64_t skipped = 0;
  std::uint64_t superseded = 0;  // replaced by a newer sample (latest wins)
  std::uint64_t stale = 0;       // too old at their turn, not written
  std::uint64_t dropped = 0;
  int readers = 0;  // matched on the pose topic
  std::string last_error;
  std::string scheduler;
};

class DdsController : public QObject {
  Q_OBJECT

 public:
  static constexpr double kDefaultRateHz = 1000.0;
  static constexpr const char* kNotBuilt =
      "DDS is not built in (Cyclone DDS was not found at build time)";
  static constexpr const char* kSourceName = "dds";

  explicit DdsController(EngineController& controller, QObject* parent = nullptr);
  ~DdsController() override;

  // Whether this build has the DDS transport.
  static bool built();
  // The topics published: "rt/hapticon/pose, twist, accel, joint_states, state".
  static QString topicsText();

  int domain() const { return domain_; }
  // 0..232; refused while publishing or taking commands. "" or why not.
  QString setDomain(int domain);

  // Publishing on/off at rate_hz (0: every cycle). "" or why not (the domain's or the
  // publisher's error, a bad rate); off on failure.
  QString setPublishing(bool on, double rate_hz = kDefaultRateHz);
  bool publishing() const { return publish_on_; }  // asked for
  bool publisherActive() const;                    // publishing now (a device connected)
  double rateHz() const { return rate_hz_; }
  const DdsPublishView& publisher() const { return publish_view_; }

  // Taking wrench commands on/off. "" or why not; off on failure.
  QString setCommands(bool on);
  bool takingCommands() const;
  int source() const { return source_; }  // the arbiter's source (0: none)
  const stream::CommandReceiverStatus& receiver() const { return receiver_status_; }
  int writers() const { return writers_; }  // matched on the command topic

  // Why publishing is not running although asked for and a device is connected ("" when none).
  QString problem() const { return problem_; }

  // Reads the counters now (the timer does it at 5 Hz while either runs).
  void refresh();

 signals:
  void ddsChanged();

 private:
  struct Impl;
  void onEngineChanged();
  QString startPublisher();
  void stopPublisher();
  void stopCommands();
  void updateTimer();

  EngineController& controller_;
  std::unique_ptr<Impl> impl_;
  int domain_ = 0;
  bool publish_on_ = false;
  double rate_hz_ = kDefaultRateHz;
  DdsPublishView publish_view_;
  int source_ = 0;
  stream::CommandReceiverStatus receiver_status_;
  int writers_ = 0;
  QString problem_;
  QTimer timer_;
};

// The controller's DdsController (made on first use, a child of the controller).
DdsController& ddsController(EngineController& controller);

}  // namespace hapticon::ui
