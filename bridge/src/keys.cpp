// CurveZMQ key files (keys.h).
#include "umf/bridge/keys.h"

#include <zmq.h>

#include <fstream>
#include <sstream>

#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf::bridge {
namespace {

namespace fs = std::filesystem;

const char* const kKeyFiles[] = {"server.pub", "server.key", "client.pub", "client.key"};

bool z85_key_decodes(const std::string& key) {
  if (key.size() != kZ85KeyLength) return false;
  uint8_t bytes[32];
  return zmq_z85_decode(bytes, key.c_str()) != nullptr;
}

void write_key(const fs::path& path, const std::string& key, bool secret) {
  write_file_atomic(path, key + "\n", secret ? 0600 : 0644);
}

}  // namespace

CurveKeyPair curve_keypair() {
  char public_z85[kZ85KeyLength + 1] = {}, secret_z85[kZ85KeyLength + 1] = {};
  if (zmq_curve_keypair(public_z85, secret_z85) != 0)
    fail("curve", std::string("cannot make a key pair: ") + zmq_strerror(zmq_errno()) +
                      " (libzmq without CURVE?)");
  return {public_z85, secret_z85};
}

void write_curve_keys(const fs::path& dir) {
  for (const char* name : kKeyFiles)
    if (fs::exists(dir / name))
      fail((dir / name).string(), "exists already (keys are never overwritten)");
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) fail(dir.string(), "cannot create the folder: " + error.message());
  const CurveKeyPair server = curve_keypair(), client = curve_keypair();
  // secret keys first: a folder with a public key but no secret one cannot be used by mistake
  write_key(dir / "server.key", server.secret_z85, true);
  write_key(dir / "client.key", client.secret_z85, true);
  write_key(dir / "server.pub", server.public_z85, false);
  write_key(dir / "client.pub", client.public_z85, false);
}

std::string read_curve_key(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file.string(), "cannot open key file");
  std::ostringstream text;
  text << in.rdbuf();
  std::string key = text.str();
  if (!key.empty() && key.back() == '\n') key.pop_back();
  if (!z85_key_decodes(key)) fail(file.string(), "not a CurveZMQ key (40 Z85 characters expected)");
  return key;
}

std::string curve_public_of(const std::string& secret_z85, const std::string& where) {
  if (!z85_key_decodes(secret_z85)) fail(where, "not a CurveZMQ key (40 Z85 characters expected)");
  char public_z85[kZ85KeyLength + 1] = {};
  if (zmq_curve_public(public_z85, secret_z85.c_str()) != 0)
    fail(where, std::string("cannot derive the public key: ") + zmq_strerror(zmq_errno()));
  return public_z85;
}

namespace {

// The public key file of a pair must belong to its secret key (a folder mixed from two
// `umf keys generate` runs would otherwise fail later as an unexplained handshake timeout).
std::string checked_public(const fs::path& public_file, const std::string& secret) {
  const std::string public_key = read_curve_key(public_file);
  if (curve_public_of(secret, public_file.string()) != public_key)
    fail(public_file.string(), "does not belong to the secret key beside it");
  return public_key;
}

}  // namespace

ServerCurveKeys read_server_keys(const fs::path& dir) {
  ServerCurveKeys keys;
  keys.server_secret = read_curve_key(dir / "server.key");
  keys.server_public = checked_public(dir / "server.pub", keys.server_secret);
  keys.client_public = read_curve_key(dir / "client.pub");
  return keys;
}

ClientCurveKeys read_client_keys(const fs::path& dir) {
  ClientCurveKeys keys;
  keys.server_public = read_curve_key(dir / "server.pub");
  keys.client_secret = read_curve_key(dir / "client.key");
  keys.client_public = checked_public(dir / "client.pub", keys.client_secret);
  return keys;
}

}  // namespace umf::bridge
