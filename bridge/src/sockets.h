// Socket set-up shared by the server and the clients. Private to the bridge library.
#pragma once

#include <chrono>
#include <string>
#include <string_view>
#include <vector>
#include <zmq.hpp>

#include "umf/bridge/keys.h"

namespace umf::bridge::detail {

// Client side of CurveZMQ: our pair and the server's public key (set before connect).
void set_client_curve(zmq::socket_t& socket, const ClientCurveKeys& keys);
// Server side: our secret key, ZAP domain "umf" (set before bind).
void set_server_curve(zmq::socket_t& socket, const ServerCurveKeys& keys);

// Binds, throwing Error("serve: <endpoint>: <reason>"), and returns the endpoint as bound
// (ZMQ_LAST_ENDPOINT: "tcp://127.0.0.1:*" comes back with its port).
std::string bind_endpoint(zmq::socket_t& socket, const std::string& endpoint);
// Connects, throwing Error("<endpoint>: <reason>") for a malformed endpoint.
void connect_endpoint(zmq::socket_t& socket, const std::string& endpoint);

// Milliseconds for zmq_poll: rounded down (so a wait never overshoots), at least 0.
long poll_ms(std::chrono::nanoseconds wait);

// Takes one whole multipart message off the socket into `parts` (cleared first); false (and
// `parts` empty) when none is waiting.
bool receive_parts(zmq::socket_t& socket, std::vector<zmq::message_t>& parts);

// The bytes of a message part.
inline std::string_view view_of(const zmq::message_t& part) {
  return {static_cast<const char*>(part.data()), part.size()};
}

}  // namespace umf::bridge::detail
