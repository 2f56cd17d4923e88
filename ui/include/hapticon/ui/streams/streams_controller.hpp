// SPDX-License-Identifier: MIT
#pragma once
// StreamsController: the console's state streams (docs/streams.md). It keeps the list of
// streams the operator asked for (endpoint, rate) and, while a device is connected, one
// stream::StateStreamer on one telemetry subscription of the engine that sends to all of them. A
// new connection starts a new streamer with the same list; a disconnection stops it and keeps the
// last counters on show. Counters are refreshed at 5 Hz (streamsChanged()).
//
// Exposure: an address outside 127.0.0.0/8 is refused unless allow_remote is passed explicitly
// (the panel's "Allow remote" checkbox); anyRemote() says when one is in the list.
//
// Threads: GUI thread only. The streamer sends on its own thread; the engine's worker only
// publishes telemetry.

#include <QObject>
#include <QString>
#include <QTimer>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hapticon/stream/endpoint.hpp"
#include "hapticon/stream/state_streamer.hpp"

namespace hapticon::ui {

class EngineController;

struct StreamRow {
  stream::Endpoint endpoint;
  double rate_hz = 0.0;           // 0: every cycle
  bool active = false;            // sending now (a device is connected)
  stream::StreamStatus counters;  // of the current connection, else of the last one
};

class StreamsController : public QObject {
  Q_OBJECT

 public:
  explicit StreamsController(EngineController& controller, QObject* parent = nullptr);
  ~StreamsController() override;

  // Adds "FORMAT:HOST:PORT" at rate_hz (0: every cycle). Returns an empty string, or why not
  // (the endpoint's parse error, a socket error, a bad rate, a duplicate).
  QString addStream(const QString& spec, double rate_hz, bool allow_remote);
  // Removes row `index` of rows(); false when out of range.
  bool removeStream(int index);

  const std::vector<StreamRow>& rows() const { return rows_; }
  bool anyRemote() const;
  bool active() const { return streamer_ != nullptr; }
  // The streamer thread's scheduling ("" when not active).
  QString schedulerText() const;
  // Why streams are not sending although a device is connected ("" when none).
  QString problem() const { return problem_; }

  // Reads the counters now (the timer does it at 5 Hz while active).
  void refresh();

 signals:
  void streamsChanged();

 private:
  void onEngineChanged();
  QString openStream(StreamRow& row);

  EngineController& controller_;
  std::vector<StreamRow> rows_;
  std::vector<int> ids_;  // the streamer's id of each row (-1: not open)
  std::unique_ptr<stream::StateStreamer> streamer_;
  QTimer timer_;
  QString problem_;
};

// The controller's StreamsController (made on first use, a child of the controller).
StreamsController& streamsController(EngineController& controller);

}  // namespace hapticon::ui
