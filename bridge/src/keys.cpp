// CurveZMQ key files (keys.h).
#include "umf/bridge/keys.h"

#include <sys/stat.h>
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
  write_file_atomic(path, key + "\n");
  if (secret && ::chmod(path.c_str(), 0600) != 0) fail(path.string(), "cannot make it private");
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

}  // namespace umf::bridge
