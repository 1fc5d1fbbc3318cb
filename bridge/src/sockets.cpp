// Socket set-up shared by the server and the clients (sockets.h).
#include "sockets.h"

#include <algorithm>

#include "umf/motion/error.h"

namespace umf::bridge::detail {

void set_client_curve(zmq::socket_t& socket, const ClientCurveKeys& keys) {
  socket.set(zmq::sockopt::curve_serverkey, keys.server_public);
  socket.set(zmq::sockopt::curve_publickey, keys.client_public);
  socket.set(zmq::sockopt::curve_secretkey, keys.client_secret);
}

void set_server_curve(zmq::socket_t& socket, const ServerCurveKeys& keys) {
  socket.set(zmq::sockopt::curve_server, 1);
  socket.set(zmq::sockopt::curve_secretkey, keys.server_secret);
  socket.set(zmq::sockopt::zap_domain, "umf");
}

std::string bind_endpoint(zmq::socket_t& socket, const std::string& endpoint) {
  try {
    socket.bind(endpoint);
  } catch (const zmq::error_t& e) {
    fail("serve: " + endpoint, std::string("cannot bind: ") + e.what());
  }
  return socket.get(zmq::sockopt::last_endpoint);
}

void connect_endpoint(zmq::socket_t& socket, const std::string& endpoint) {
  try {
    socket.connect(endpoint);
  } catch (const zmq::error_t& e) {
    fail(endpoint, std::string("cannot connect: ") + e.what());
  }
}

bool receive_parts(zmq::socket_t& socket, std::vector<zmq::message_t>& parts) {
  parts.clear();
  zmq::message_t part;
  if (!socket.recv(part, zmq::recv_flags::dontwait)) return false;
  parts.push_back(std::move(part));
  // the rest of a multipart message is there once its first part is
  while (parts.back().more()) {
    zmq::message_t next;
    (void)socket.recv(next);
    parts.push_back(std::move(next));
  }
  return true;
}

long poll_ms(std::chrono::nanoseconds wait) {
  return std::max<long>(0, std::chrono::duration_cast<std::chrono::milliseconds>(wait).count());
}

}  // namespace umf::bridge::detail
