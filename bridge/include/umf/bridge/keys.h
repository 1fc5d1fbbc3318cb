// CurveZMQ key pairs for the bridge (`umf keys generate DIR`, `umf serve --curve DIR`).
//
// A key folder holds two pairs, each a text file with one Z85 key (40 characters) and a newline:
//   server.pub, server.key   the server's public and secret key
//   client.pub, client.key   the (one) client pair the server accepts
// Secret keys are written with mode 0600. The server reads server.key (and client.pub, which its
// ZAP handler accepts and nothing else); clients read client.key, client.pub and server.pub.
#pragma once

#include <filesystem>
#include <string>

namespace umf::bridge {

inline constexpr size_t kZ85KeyLength = 40;

struct CurveKeyPair {
  std::string public_z85;  // 40 characters
  std::string secret_z85;  // 40 characters
};

// A fresh key pair from libzmq (zmq_curve_keypair). Throws Error when libzmq lacks CURVE.
CurveKeyPair curve_keypair();

// Writes server and client pairs into `dir` (created if missing; refused when any key file is
// already there, so keys are never overwritten by accident). Files are written to temporaries
// and renamed.
void write_curve_keys(const std::filesystem::path& dir);

// One key file: 40 Z85 characters that decode (zmq_z85_decode), optional trailing newline.
// Throws Error("<file>: ...") otherwise.
std::string read_curve_key(const std::filesystem::path& file);

// The public key of a secret key (zmq_curve_public), to check that a pair belongs together.
std::string curve_public_of(const std::string& secret_z85, const std::string& where);

}  // namespace umf::bridge

namespace umf::bridge {

// What `umf serve --curve DIR` reads: its own pair (server.key, and server.pub checked against
// it) and the one client public key its ZAP handler accepts (client.pub).
struct ServerCurveKeys {
  std::string server_public;
  std::string server_secret;
  std::string client_public;
};
ServerCurveKeys read_server_keys(const std::filesystem::path& dir);

// What a client reads: the server's public key and its own pair (client.key, client.pub).
struct ClientCurveKeys {
  std::string server_public;
  std::string client_public;
  std::string client_secret;
};
ClientCurveKeys read_client_keys(const std::filesystem::path& dir);

}  // namespace umf::bridge
