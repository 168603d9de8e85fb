#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "server/access.hpp"

namespace cocarry::server {

/// Everything the HTTP/WebSocket server needs to run; validated by the command line
/// (cli.hpp) before the server starts.
struct ServerParams {
  /// Address to bind: an IPv4 literal ("127.0.0.1") or an IPv6 literal without brackets ("::1").
  std::string host = "127.0.0.1";
  /// TCP port; 0 lets the OS choose a free one (the bound URL is reported by HttpServer::start).
  std::uint16_t port = 8080;
  /// Root of the static files (the dashboard); must be an existing directory.
  std::string web_root;
  /// Directory for persistent data (created if missing).
  std::string data_dir = "data";
  /// Folder of the robot description (cosero.urdf); must be an existing directory.
  std::string robot_dir;
  /// Largest accepted request body; larger bodies get 413.
  std::size_t body_limit_bytes = 1024 * 1024;
  /// Deepest nesting of arrays and objects accepted in a JSON body or WebSocket message;
  /// deeper ones get 400 (the API's deepest document, a parcours, needs 5).
  int json_max_depth = 64;
  /// Largest accepted request line plus header fields; larger get 431.
  std::size_t header_limit_bytes = 16 * 1024;
  /// A whole request (or the idle gap before the next keep-alive request) must arrive
  /// within this time, else the connection is closed (defends against slowloris).
  double read_timeout_s = 15.0;
  /// A response must be taken by the client within this time, else the connection is closed.
  double write_timeout_s = 30.0;
  /// Threads running the network event loop.
  int threads = 2;
  /// Rate of the WebSocket heartbeat message.
  double heartbeat_hz = 1.0;
  /// Messages queued per WebSocket client (besides the one being written); when full,
  /// the oldest queued message is dropped.
  std::size_t ws_queue_messages = 64;
  /// Kernel send buffer of a WebSocket connection (SO_SNDBUF); 0 keeps the OS default.
  /// A small buffer keeps a slow client's data fresh: old messages are dropped from
  /// the queue instead of waiting in the kernel.
  std::size_t ws_send_buffer_bytes = 0;
  /// Back-pressure of the carry API: tasks submitted on their own that may wait in the
  /// queue, and experiment trials that may be queued or running; beyond, 429.
  std::size_t max_queued_tasks = 64;
  std::size_t max_experiment_trials = 1000;
  /// SCHED_FIFO priority of the live robot's thread during a carry (1..99; 0: normal
  /// scheduling); CarryServiceParams::live_realtime_priority says why 50.
  int realtime_priority = 50;
  /// Token, open reads and CORS origins (access.hpp). A host beyond loopback requires a
  /// token (the command line refuses to start without one).
  AccessParams access;
  /// On shutdown, connections still open after this time are cut.
  double shutdown_grace_s = 1.0;
};

}  // namespace cocarry::server
