// Tests for control.h: valid requests parsed into their fields, a table of malformed requests
// each answered with a one-line error, request round trips, replies, and random bytes.
#include <gtest/gtest.h>

#include <random>

#include "errors.h"
#include "umf/bridge/control.h"

namespace umf::bridge {
namespace {

using nlohmann::json;

ControlRequest parsed(std::string_view text) {
  const ParsedControl p = parse_control_request(text);
  EXPECT_TRUE(p.request.has_value()) << text << " -> " << p.error;
  return p.request.value_or(ControlRequest{});
}

TEST(ControlRequests, ValidRequestsParseIntoTheirFields) {
  ControlRequest r = parsed(R"({"cmd": "play", "scene": "s1", "rate": 2.5, "loop": true,
                                "from": 10, "paced": false})");
  EXPECT_EQ(r.cmd, Command::kPlay);
  EXPECT_EQ(r.scene, "s1");
  EXPECT_EQ(r.rate, 2.5);
  EXPECT_TRUE(r.loop);
  EXPECT_FALSE(r.paced);
  EXPECT_EQ(r.frame, 10);

  r = parsed(R"({"cmd": "play", "scene": "s1"})");  // defaults
  EXPECT_EQ(r.rate, 1.0);
  EXPECT_FALSE(r.loop);
  EXPECT_TRUE(r.paced);
  EXPECT_EQ(r.frame, 0);
  EXPECT_EQ(parsed(R"({"cmd": "play", "scene": "s1", "rate": 100})").rate, 100.0);
  EXPECT_EQ(parsed(R"({"cmd": "play", "scene": "s1", "rate": null})").rate, 1.0);

  r = parsed(R"({"cmd": "load", "path": "/data/walk.npz", "scene": "walk"})");
  EXPECT_EQ(r.cmd, Command::kLoad);
  EXPECT_EQ(r.path, "/data/walk.npz");
  EXPECT_EQ(r.scene, "walk");
  EXPECT_EQ(parsed(R"({"cmd": "load", "path": "a.npz"})").scene, "");

  r = parsed(R"({"cmd": "generate", "text": "two people dance", "people": 2,
                 "seed": 18446744073709551615, "duration_s": 4})");
  EXPECT_EQ(r.cmd, Command::kGenerate);
  EXPECT_EQ(r.text, "two people dance");
  EXPECT_EQ(r.people, 2);
  EXPECT_EQ(r.seed, 18446744073709551615ull);
  EXPECT_EQ(r.duration_s, 4.0);
  EXPECT_FALSE(parsed(R"({"cmd": "generate", "text": "a walk"})").people.has_value());
  // Multi-byte UTF-8 (2, 3 and 4 bytes) is valid text.
  EXPECT_EQ(
      parsed("{\"cmd\": \"generate\", \"text\": \"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80\"}")
          .text,
      "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x98\x80");

  r = parsed(R"({"cmd": "seek", "scene": "s-2", "frame": 3.0})");  // integral floats count
  EXPECT_EQ(r.cmd, Command::kSeek);
  EXPECT_EQ(r.frame, 3);
  for (const auto& [text, cmd] :
       {std::pair{R"({"cmd": "pause", "scene": "a"})", Command::kPause},
        std::pair{R"({"cmd": "resume", "scene": "a"})", Command::kResume},
        std::pair{R"({"cmd": "stop", "scene": "a"})", Command::kStop},
        std::pair{R"({"cmd": "snapshot", "scene": "a"})", Command::kSnapshot},
        std::pair{R"({"cmd": "status"})", Command::kStatus},
        std::pair{R"({"cmd": "list", "protocol": 1})", Command::kList}})
    EXPECT_EQ(parsed(text).cmd, cmd) << text;

  r = parsed(R"({"cmd": "status", "request_id": "abc"})");
  EXPECT_EQ(r.request_id, "abc");
  EXPECT_EQ(parsed(R"({"cmd": "status", "request_id": 42})").request_id, 42);
}

TEST(ControlRequests, MalformedRequestsEachGetAnError) {
  const std::string big(kMaxControlBytes + 1, ' ');
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "request: not valid JSON"},
      {big, "request: 65537 bytes, over the 65536-byte limit"},
      {"\xff\xfe{}", "request: not valid UTF-8 (byte 0)"},
      {"{\"cmd\": \"status\", \"x\": \"\xc0\xaf\"}", "request: not valid UTF-8 (byte 24)"},
      {"{\"cmd\": \"play\", \"scene\": \"\xed\xa0\x80\"}", "request: not valid UTF-8"},
      {"{\"cmd\": \"status\"", "request: not valid JSON (syntax error near byte 17)"},
      {"{\"cmd\": \"status\"} {}", "request: not valid JSON"},
      {"{\"cmd\": NaN}", "request: not valid JSON"},
      {"{\"cmd\": \"play\", \"scene\": \"s1\", \"rate\": Infinity}", "request: not valid JSON"},
      {"[\"play\"]", "request: expected a JSON object, got array"},
      {"\"status\"", "request: expected a JSON object, got string"},
      {"null", "request: expected a JSON object, got null"},
      {"{}", "request: key 'cmd': missing"},
      {R"({"cmd": 3})", "request: key 'cmd': expected a string, got number"},
      {R"({"cmd": "dance"})", "request: unknown cmd of 5 bytes; expected load, generate"},
      {R"({"cmd": "PLAY", "scene": "s1"})", "request: unknown cmd"},
      {R"({"cmd": "play"})", "play: key 'scene': missing"},
      {R"({"cmd": "play", "scene": 1})", "play: key 'scene': expected a string, got number"},
      {R"({"cmd": "play", "scene": "s 1"})", "play: key 'scene': scene id of 3 bytes is not"},
      {R"({"cmd": "play", "scene": ""})", "play: key 'scene': scene id of 0 bytes"},
      {R"({"cmd": "play", "scene": "s1", "rate": 0})",
       "play: key 'rate': expected a number in (0.0, 100.0]"},
      {R"({"cmd": "play", "scene": "s1", "rate": -1})", "play: key 'rate'"},
      {R"({"cmd": "play", "scene": "s1", "rate": 100.5})", "play: key 'rate'"},
      {R"({"cmd": "play", "scene": "s1", "rate": 1e308})", "play: key 'rate'"},
      {R"({"cmd": "play", "scene": "s1", "rate": 1e999})",
       "request: not valid JSON (a number out of range)"},
      {R"({"cmd": "play", "scene": "s1", "rate": "2"})", "play: key 'rate': expected a number"},
      {R"({"cmd": "play", "scene": "s1", "loop": 1})",
       "play: key 'loop': expected true or false, got number"},
      {R"({"cmd": "play", "scene": "s1", "from": -1})",
       "play: key 'from': expected a whole number in 0..999999"},
      {R"({"cmd": "play", "scene": "s1", "from": 1.5})", "play: key 'from'"},
      {R"({"cmd": "play", "scene": "s1", "from": 99999999999999999999999})", "play: key 'from'"},
      {R"({"cmd": "play", "scene": "s1", "rat": 2})",
       "play: unknown key 'rat' (keys: cmd, protocol, request_id, scene, rate, loop, paced, from)"},
      {R"({"cmd": "play", "scene": "s1", "a.b\n": 2})", "play: unknown key of 4 bytes"},
      {R"({"cmd": "seek", "scene": "s1"})", "seek: key 'frame': missing"},
      {R"({"cmd": "seek", "scene": "s1", "frame": 1000000})", "seek: key 'frame'"},
      {R"({"cmd": "seek", "scene": "s1", "frame": [3]})", "got array"},
      {R"({"cmd": "seek", "scene": "s1", "frame": {"a": [1, [2, [3]]]}})", "got object"},
      {R"({"cmd": "load"})", "load: key 'path': missing"},
      {R"({"cmd": "load", "path": ""})", "load: key 'path': empty"},
      {R"({"cmd": "load", "path": "a\u0000b"})", "load: key 'path': contains a NUL character"},
      {"{\"cmd\": \"load\", \"path\": \"" + std::string(5000, 'a') + "\"}",
       "load: key 'path': longer than 4096 bytes"},
      {R"({"cmd": "generate", "text": ""})", "generate: key 'text': empty"},
      {R"({"cmd": "generate", "text": "x", "people": 0})", "generate: key 'people'"},
      {R"({"cmd": "generate", "text": "x", "people": 65})", "generate: key 'people'"},
      {R"({"cmd": "generate", "text": "x", "seed": -5})", "generate: key 'seed'"},
      {R"({"cmd": "generate", "text": "x", "seed": 1.5})", "generate: key 'seed'"},
      {R"({"cmd": "status", "scene": "s1"})", "status: unknown key 'scene'"},
      {R"({"cmd": "status", "protocol": 2})",
       "status: key 'protocol': this server speaks protocol 1"},
      {R"({"cmd": "status", "request_id": [1]})", "request: key 'request_id'"},
      {std::string(20000, '[') + std::string(20000, ']'),
       "request: JSON nested deeper than 8 levels"},
      {R"({"cmd": "status", "x": {"a": {"b": {"c": {"d": {"e": {"f": {"g": {"h": {}}}}}}}}}})",
       "request: JSON nested deeper than 8 levels"},
  };
  ASSERT_GE(cases.size(), 20u);
  for (const auto& [text, expected] : cases) {
    const ParsedControl p = parse_control_request(text);
    EXPECT_FALSE(p.request.has_value()) << text;
    EXPECT_NE(p.error.find(expected), std::string::npos) << p.error << " / " << expected;
    EXPECT_EQ(p.error.find('\n'), std::string::npos) << p.error;
    // Every error makes a valid reply.
    const json reply = json::parse(error_reply(p.error, p.request_id));
    EXPECT_EQ(reply["ok"], false);
  }
}

TEST(ControlRequests, ErrorsEchoAReadableRequestId) {
  const ParsedControl p = parse_control_request(R"({"cmd": "nope", "request_id": 7})");
  EXPECT_EQ(p.request_id, 7);
  const json reply = json::parse(error_reply(p.error, p.request_id));
  EXPECT_EQ(reply["request_id"], 7);
  EXPECT_EQ(parse_control_request("{").request_id, nullptr);
}

TEST(ControlRequests, OwnLimitOnSize) {
  EXPECT_EQ(parse_control_request(R"({"cmd": "status"})", 10).error,
            "request: 17 bytes, over the 10-byte limit");
}

TEST(ControlRequests, RequestTextRoundTrips) {
  std::vector<ControlRequest> requests(6);
  requests[0].cmd = Command::kPlay;
  requests[0].scene = "s1";
  requests[0].rate = 0.5;
  requests[0].loop = true;
  requests[0].paced = false;
  requests[0].frame = 12;
  requests[0].request_id = "r1";
  requests[1].cmd = Command::kGenerate;
  requests[1].text = "a person waves";
  requests[1].people = 3;
  requests[1].seed = 99;
  requests[1].duration_s = 2.5;
  requests[2].cmd = Command::kLoad;
  requests[2].path = "/tmp/a b.npz";
  requests[3].cmd = Command::kSeek;
  requests[3].scene = "x";
  requests[3].frame = 999999;
  requests[4].cmd = Command::kList;
  requests[5].cmd = Command::kSnapshot;
  requests[5].scene = "x";
  for (const ControlRequest& r : requests) {
    const std::string text = control_request_text(r);
    EXPECT_EQ(parsed(text), r) << text;
  }
}

TEST(ControlReplies, OkAndErrorReplies) {
  EXPECT_EQ(ok_reply(), R"({"ok":true})");
  EXPECT_EQ(ok_reply({{"scene", "s1"}, {"frame", 3}}, "r9"),
            R"({"frame":3,"ok":true,"request_id":"r9","scene":"s1"})");
  EXPECT_EQ(error_reply("play: scene 's9' is not loaded"),
            R"({"error":"play: scene 's9' is not loaded","ok":false})");
  // Invalid UTF-8 and newlines in a message still make valid one-line JSON.
  const json reply = json::parse(error_reply("bad \xff\nline"));
  EXPECT_EQ(reply["error"], "bad \xef\xbf\xbd line");

  EXPECT_EQ(parse_reply(ok_reply({{"frame", 4}}), "ctl")["frame"], 4);
  EXPECT_EQ(test::error_of([] { parse_reply(error_reply("seek: key 'frame': missing"), "ctl"); }),
            "ctl: server: seek: key 'frame': missing");
  EXPECT_EQ(test::error_of([] { parse_reply("{\"ok\": 1}", "ctl"); }),
            "ctl: reply: key 'ok': expected true or false");
  EXPECT_EQ(test::error_of([] { parse_reply("nope", "ctl"); }),
            "ctl: reply: not valid JSON (syntax error near byte 2)");
}

TEST(ControlRequests, RandomBytesAndMutationsNeverThrow) {
  const std::string seed_text =
      R"({"cmd": "play", "scene": "s1", "rate": 2.5, "loop": true, "from": 10})";
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int i = 0; i < 20000; ++i) {
    std::string text = seed_text;
    const int edits = 1 + i % 4;
    for (int k = 0; k < edits; ++k) text[rng() % text.size()] = static_cast<char>(byte(rng));
    if (i % 5 == 0) text = std::string(rng() % 64, static_cast<char>(byte(rng)));
    const ParsedControl p = parse_control_request(text);
    EXPECT_NE(p.request.has_value(), !p.error.empty());
  }
}

}  // namespace
}  // namespace umf::bridge
