// SPDX-License-Identifier: MIT
#pragma once
// CommandsController: the console's command port (docs/streams.md, "Commands in"). It owns one
// stream::CommandReceiver listening on the endpoint the operator chose; the receiver posts every
// accepted command through the console's arbiter (EngineController::commands(), one source named
// "udp FORMAT:HOST:PORT") into whichever engine is connected. The port keeps listening across
// connect and disconnect: with no device connected, commands are received and counted and go
// nowhere. What the operator sees is refreshed at 5 Hz (commandsChanged()): the receiver's
// counters and client, the arbiter's sources, and the engine's side of the command (the newest
// sample's ExternalWrenchTelemetry).
//
// Exposure: an address outside 127.0.0.0/8 is refused unless allow_remote is passed (the Streams
// tab's one "Allow remote" checkbox); remote() says when the port listens on one.
//
// Threads: GUI thread only. The receiver runs its own thread, which takes the arbiter's mutex
// for each command; it is stopped before the EngineController's arbiter goes
// (EngineController::closing()).

#include <QObject>
#include <QString>
#include <QTimer>
#include <memory>
#include <optional>
#include <vector>

#include "hapticon/core/engine/external_wrench.hpp"
#include "hapticon/stream/command_arbiter.hpp"
#include "hapticon/stream/command_receiver.hpp"
#include "hapticon/stream/endpoint.hpp"

namespace hapticon::ui {

class EngineController;

class CommandsController : public QObject {
  Q_OBJECT

 public:
  explicit CommandsController(EngineController& controller, QObject* parent = nullptr);
  ~CommandsController() override;

  // Listens on "FORMAT:HOST:PORT" (stopping a port already open first). Returns an empty string,
  // or why not (the endpoint's parse error, the remote refusal, the socket's error); nothing
  // changes on failure.
  QString listen(const QString& spec, bool allow_remote);
  // Stops listening and gives the arbiter's slot up; the last counters stay on show.
  void stop();

  bool listening() const { return receiver_ != nullptr; }
  // The endpoint listened on (or last listened on); its port is the bound one.
  const std::optional<stream::Endpoint>& endpoint() const { return endpoint_; }
  bool remote() const { return listening() && endpoint_ && !endpoint_->loopback; }

  // As of the last refresh().
  const stream::CommandReceiverStatus& receiver() const { return receiver_status_; }
  const std::vector<stream::CommandSourceStatus>& sources() const { return sources_; }
  int source() const { return source_; }  // this port's source in the arbiter (0: none)
  // The engine's side: the newest sample's external command (nullopt when no device is
  // connected or no sample came yet), and whether force output is on.
  const std::optional<core::ExternalWrenchTelemetry>& engineSide() const { return engine_side_; }
  bool connected() const;
  bool forceEnabled() const;

  // Reads everything now (the timer does it at 5 Hz).
  void refresh();

 signals:
  void commandsChanged();

 private:
  EngineController& controller_;
  std::optional<stream::Endpoint> endpoint_;
  std::unique_ptr<stream::CommandReceiver> receiver_;
  int source_ = 0;
  stream::CommandReceiverStatus receiver_status_;
  std::vector<stream::CommandSourceStatus> sources_;
  std::optional<core::ExternalWrenchTelemetry> engine_side_;
  QTimer timer_;
};

// The controller's CommandsController (made on first use, a child of the controller).
CommandsController& commandsController(EngineController& controller);

}  // namespace hapticon::ui
