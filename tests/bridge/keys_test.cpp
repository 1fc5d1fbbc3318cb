// Tests for keys.cpp: a key folder of two pairs (secret keys private), keys read back and
// matching their pairs, no overwriting, malformed key files named; and a real CURVE handshake on
// loopback: a client with the server's public key gets its reply, one with a wrong server key
// gets nothing.
#include "umf/bridge/keys.h"

#include <gtest/gtest.h>
#include <sys/stat.h>

#include <zmq.hpp>

#include "errors.h"
#include "test_paths.h"
#include "umf/motion/io.h"

namespace umf::bridge {
namespace {

namespace fs = std::filesystem;

TEST(KeysTest, GenerateReadAndMatch) {
  const fs::path dir = test::scratch_dir() / "keys";
  write_curve_keys(dir);
  for (const char* name : {"server.pub", "server.key", "client.pub", "client.key"})
    ASSERT_TRUE(fs::exists(dir / name)) << name;
  struct stat st {};
  ASSERT_EQ(::stat((dir / "server.key").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  const std::string server_secret = read_curve_key(dir / "server.key");
  EXPECT_EQ(server_secret.size(), kZ85KeyLength);
  EXPECT_EQ(curve_public_of(server_secret, "server.key"), read_curve_key(dir / "server.pub"));
  EXPECT_EQ(curve_public_of(read_curve_key(dir / "client.key"), "client.key"),
            read_curve_key(dir / "client.pub"));
  EXPECT_NE(read_curve_key(dir / "client.pub"), read_curve_key(dir / "server.pub"));
  EXPECT_NE(test::error_of([&] { write_curve_keys(dir); }).find("exists already"),
            std::string::npos);
}

TEST(KeysTest, MalformedKeyFilesAreNamed) {
  const fs::path dir = test::scratch_dir();
  write_file_atomic(dir / "short.key", std::string("abc\n"));
  EXPECT_EQ(test::error_of([&] { read_curve_key(dir / "short.key"); }),
            (dir / "short.key").string() + ": not a CurveZMQ key (40 Z85 characters expected)");
  EXPECT_EQ(test::error_of([&] { read_curve_key(dir / "none.key"); }),
            (dir / "none.key").string() + ": cannot open key file");
  write_file_atomic(dir / "bad.key", std::string(40, '"') + "\n");  // '"' is not Z85
  EXPECT_NE(test::error_of([&] { read_curve_key(dir / "bad.key"); }).find("not a CurveZMQ key"),
            std::string::npos);
}

// A REP server with CURVE on an ephemeral loopback port; a REQ client asks once.
bool handshake_answers(const CurveKeyPair& server, const std::string& server_public_for_client) {
  zmq::context_t ctx;
  zmq::socket_t rep(ctx, zmq::socket_type::rep);
  rep.set(zmq::sockopt::curve_server, 1);
  rep.set(zmq::sockopt::curve_secretkey, server.secret_z85);
  rep.set(zmq::sockopt::linger, 0);
  rep.bind("tcp://127.0.0.1:*");
  const std::string endpoint = rep.get(zmq::sockopt::last_endpoint);
  const CurveKeyPair client = curve_keypair();
  zmq::socket_t req(ctx, zmq::socket_type::req);
  req.set(zmq::sockopt::curve_serverkey, server_public_for_client);
  req.set(zmq::sockopt::curve_publickey, client.public_z85);
  req.set(zmq::sockopt::curve_secretkey, client.secret_z85);
  req.set(zmq::sockopt::linger, 0);
  req.connect(endpoint);
  req.send(zmq::str_buffer("ping"), zmq::send_flags::dontwait);
  zmq::pollitem_t items[] = {{rep.handle(), 0, ZMQ_POLLIN, 0}};
  if (zmq::poll(items, 1, std::chrono::milliseconds(1500)) == 0) return false;
  zmq::message_t msg;
  if (!rep.recv(msg)) return false;
  rep.send(zmq::str_buffer("pong"));
  zmq::pollitem_t back[] = {{req.handle(), 0, ZMQ_POLLIN, 0}};
  if (zmq::poll(back, 1, std::chrono::milliseconds(1500)) == 0) return false;
  return req.recv(msg).has_value() && msg.to_string() == "pong";
}

TEST(KeysTest, CurveHandshakeNeedsTheServersPublicKey) {
  const CurveKeyPair server = curve_keypair();
  EXPECT_TRUE(handshake_answers(server, server.public_z85));
  EXPECT_FALSE(handshake_answers(server, curve_keypair().public_z85));
}

}  // namespace
}  // namespace umf::bridge
