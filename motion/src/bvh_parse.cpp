// BVH parser and forward kinematics (see bvh.h for the format).
//
// The hierarchy is read as a stream of whitespace-separated words (so layout and CRLF line ends
// do not matter); the motion section is read line by line, because a frame is one line and a line
// with the wrong number of values is the most common corruption worth reporting precisely.
#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <numbers>
#include <unordered_map>

#include "umf/motion/bvh.h"
#include "umf/motion/error.h"
#include "umf/motion/io.h"

namespace umf {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kMinFrameTime_s = 1e-4;  // 10 kHz: faster than any capture system
constexpr double kMaxFrameTime_s = 60.0;  // a frame a minute is not motion capture

struct Word {
  std::string_view text;
  int line = 0;  // 1-based
};

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v'; }

// Reads words and lines from the text, tracking line numbers for messages.
class Reader {
 public:
  Reader(std::string_view text, const std::string& name) : text_(text), name_(name) {}

  [[noreturn]] void error(int line, const std::string& what) const {
    fail(name_, "line " + std::to_string(line) + ": " + what);
  }
  int line() const { return line_; }

  // The next word, or nothing at the end of the text.
  std::optional<Word> next_word() {
    skip_space();
    if (pos_ >= text_.size()) return std::nullopt;
    const size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return Word{text_.substr(start, pos_ - start), line_};
  }

  // The rest of the current line without surrounding blanks (consumes the line end).
  std::string_view rest_of_line() {
    const size_t start = pos_;
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    std::string_view rest = text_.substr(start, pos_ - start);
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
    return trim(rest);
  }

  // The next line holding anything but blanks; nothing at the end of the text.
  std::optional<Word> next_nonblank_line() {
    while (pos_ < text_.size()) {
      const int line = line_;
      std::string_view l = rest_of_line();
      if (!l.empty()) return Word{l, line};
    }
    return std::nullopt;
  }

  static std::string_view trim(std::string_view s) {
    while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
    return s;
  }

 private:
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }

  std::string_view text_;
  const std::string& name_;
  size_t pos_ = 0;
  int line_ = 1;
};

std::string shown(std::string_view s) {
  constexpr size_t kMaxShown = 40;  // keep one-line messages short even for binary garbage
  // appended piece by piece: "'" + std::string(...) trips GCC 12's -Wrestrict false positive
  std::string out = "'";
  out.append(s.substr(0, kMaxShown));
  out.append(s.size() > kMaxShown ? "...'" : "'");
  return out;
}

// A finite number; from_chars rejects a leading '+', which some writers emit.
double parse_number(const Reader& reader, const Word& word) {
  std::string_view s = word.text;
  if (s.size() > 1 && s.front() == '+') s.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (ec != std::errc() || end != s.data() + s.size())
    reader.error(word.line, "bad number " + shown(word.text));
  if (!std::isfinite(value)) reader.error(word.line, "non-finite value " + shown(word.text));
  return value;
}

std::optional<BvhChannel> channel_from_name(std::string_view s) {
  if (s == "Xposition") return BvhChannel::kXposition;
  if (s == "Yposition") return BvhChannel::kYposition;
  if (s == "Zposition") return BvhChannel::kZposition;
  if (s == "Xrotation") return BvhChannel::kXrotation;
  if (s == "Yrotation") return BvhChannel::kYrotation;
  if (s == "Zrotation") return BvhChannel::kZrotation;
  return std::nullopt;
}

// Parses the HIERARCHY section into clip.joints.
class HierarchyParser {
 public:
  HierarchyParser(Reader& reader, BvhClip& clip) : reader_(reader), clip_(clip) {}

  void parse() {
    const auto first = reader_.next_word();
    if (!first) reader_.error(reader_.line(), "empty file");
    if (first->text != "HIERARCHY")
      reader_.error(first->line, "missing HIERARCHY: expected it, got " + shown(first->text));
    const auto root = reader_.next_word();
    if (!root || root->text != "ROOT")
      reader_.error(root ? root->line : reader_.line(),
                    "missing ROOT: expected it, got " + (root ? shown(root->text) : "end of file"));
    parse_joint(-1, root->line);
    if (clip_.num_channels == 0) reader_.error(root->line, "the hierarchy has no channels");
  }

 private:
  // Parses "<name> { ... }" after ROOT or JOINT; `line` is the keyword's line.
  void parse_joint(int parent, int line) {
    std::string_view name = reader_.rest_of_line();
    bool brace_read = false;  // "JOINT Name {" on one line
    if (!name.empty() && name.back() == '{') {
      name = Reader::trim(name.substr(0, name.size() - 1));
      brace_read = true;
    }
    if (name.empty()) reader_.error(line, "joint without a name");
    check_name(name, line);
    const int index = add_joint(std::string(name), parent, false, line);
    if (!brace_read) expect_open_brace(name);

    bool has_offset = false;
    for (;;) {
      const auto word = reader_.next_word();
      if (!word)
        reader_.error(reader_.line(), "unbalanced braces: end of file inside joint " + shown(name) +
                                          " (line " + std::to_string(line) + ")");
      const std::string_view w = word->text;
      if (w == "}") break;
      if (w == "OFFSET") {
        clip_.joints[index].offset = read_vector();
        has_offset = true;
      } else if (w == "CHANNELS") {
        read_channels(index, word->line);
      } else if (w == "JOINT") {
        parse_joint(index, word->line);
      } else if (w == "End") {
        parse_end_site(index, *word);
      } else if (w == "MOTION" || w == "ROOT") {
        reader_.error(word->line, "unbalanced braces: " + std::string(w) + " inside joint " +
                                      shown(name) + " (line " + std::to_string(line) + ")");
      } else {
        reader_.error(word->line, "unexpected " + shown(w) + " in joint " + shown(name));
      }
    }
    if (!has_offset) reader_.error(line, "joint " + shown(name) + " has no OFFSET");
  }

  // "End Site { OFFSET x y z }"
  void parse_end_site(int parent, const Word& end_word) {
    const auto site = reader_.next_word();
    if (!site || site->text != "Site")
      reader_.error(end_word.line, "expected 'End Site'");
    const int index =
        add_joint(clip_.joints[parent].name + "/End", parent, true, end_word.line);
    expect_open_brace("End Site");
    const auto offset = reader_.next_word();
    if (!offset || offset->text != "OFFSET")
      reader_.error(offset ? offset->line : reader_.line(), "End Site without OFFSET");
    clip_.joints[index].offset = read_vector();
    const auto close = reader_.next_word();
    if (close && close->text == "}") return;
    if (close && close->text != "MOTION" && close->text != "JOINT")
      reader_.error(close->line, "unexpected " + shown(close->text) + " in the End Site of line " +
                                     std::to_string(end_word.line));
    reader_.error(close ? close->line : reader_.line(),
                  "unbalanced braces: no '}' closing the End Site of line " +
                      std::to_string(end_word.line));
  }

  int add_joint(std::string name, int parent, bool end_site, int line) {
    if (static_cast<int>(clip_.joints.size()) >= kMaxBvhJoints)
      reader_.error(line, "too many joints (more than " + std::to_string(kMaxBvhJoints) + ")");
    BvhJoint joint;
    joint.name = std::move(name);
    joint.parent = parent;
    joint.end_site = end_site;
    joint.first_channel = clip_.num_channels;
    clip_.joints.push_back(std::move(joint));
    return static_cast<int>(clip_.joints.size()) - 1;
  }

  void check_name(std::string_view name, int line) {
    const auto [it, inserted] = first_line_.emplace(std::string(name), line);
    if (!inserted)
      reader_.error(line, "duplicate joint name " + shown(name) + " (first on line " +
                              std::to_string(it->second) + ")");
  }

  void expect_open_brace(std::string_view what) {
    const auto brace = reader_.next_word();
    if (!brace || brace->text != "{")
      reader_.error(brace ? brace->line : reader_.line(),
                    "expected '{' after " + shown(what) + ", got " +
                        (brace ? shown(brace->text) : "end of file"));
  }

  Vector3d read_vector() {
    Vector3d v;
    for (int i = 0; i < 3; ++i) v[i] = parse_number(reader_, need_word("a number of OFFSET"));
    return v;
  }

  void read_channels(int index, int line) {
    BvhJoint& joint = clip_.joints[index];
    if (!joint.channels.empty()) reader_.error(line, "second CHANNELS in joint " + shown(joint.name));
    const Word count_word = need_word("the channel count");
    int count = -1;
    const auto [end, ec] = std::from_chars(count_word.text.data(),
                                           count_word.text.data() + count_word.text.size(), count);
    if (ec != std::errc() || end != count_word.text.data() + count_word.text.size() || count < 0 ||
        count > 6)
      reader_.error(count_word.line, "bad channel count " + shown(count_word.text) + " (0 to 6)");
    for (int k = 0; k < count; ++k) {
      const Word w = need_word("a channel name");
      const auto channel = channel_from_name(w.text);
      if (!channel) reader_.error(w.line, "unknown channel name " + shown(w.text));
      for (BvhChannel seen : joint.channels)
        if (seen == *channel) reader_.error(w.line, "channel " + shown(w.text) + " listed twice");
      joint.channels.push_back(*channel);
    }
    // Channels are laid out in hierarchy order, so this joint's columns start here.
    joint.first_channel = clip_.num_channels;
    clip_.num_channels += count;
  }

  Word need_word(const std::string& what) {
    const auto w = reader_.next_word();
    if (!w) reader_.error(reader_.line(), "end of file while reading " + what);
    return *w;
  }

  Reader& reader_;
  BvhClip& clip_;
  std::unordered_map<std::string, int> first_line_;  // joint name -> line it was declared on
};

// The value after "Frames:" or "Frame Time:" (which may be glued to the colon).
Word header_value(Reader& reader, std::string_view rest, int line, const std::string& what) {
  rest = Reader::trim(rest);
  if (!rest.empty()) return Word{rest, line};
  const auto w = reader.next_word();
  if (!w) reader.error(line, "end of file after " + what);
  return *w;
}

void parse_motion_header(Reader& reader, BvhClip& clip) {
  const auto motion = reader.next_word();
  if (!motion) reader.error(reader.line(), "missing MOTION after the hierarchy");
  if (motion->text == "}") reader.error(motion->line, "unbalanced braces: '}' without '{'");
  if (motion->text == "ROOT") reader.error(motion->line, "more than one ROOT is not supported");
  if (motion->text != "MOTION")
    reader.error(motion->line, "missing MOTION: expected it, got " + shown(motion->text));

  const auto frames = reader.next_word();
  if (!frames || frames->text.substr(0, 7) != "Frames:")
    reader.error(frames ? frames->line : reader.line(), "expected 'Frames:' after MOTION");
  const Word frames_value = header_value(reader, frames->text.substr(7), frames->line, "Frames:");
  const double num_frames = parse_number(reader, frames_value);
  if (num_frames != std::floor(num_frames) || num_frames < 0)
    reader.error(frames_value.line, "bad frame count " + shown(frames_value.text));
  if (num_frames == 0) reader.error(frames_value.line, "zero frames");
  if (num_frames > static_cast<double>(kMaxFrames))
    reader.error(frames_value.line, "too many frames: " + std::string(frames_value.text) +
                                        " (the limit is " + std::to_string(kMaxFrames) + ")");
  clip.num_frames = static_cast<int64_t>(num_frames);

  const auto frame = reader.next_word();
  const auto time = reader.next_word();
  if (!frame || !time || frame->text != "Frame" || time->text.substr(0, 5) != "Time:")
    reader.error(frame ? frame->line : reader.line(), "expected 'Frame Time:' after Frames:");
  const Word time_value = header_value(reader, time->text.substr(5), time->line, "Frame Time:");
  clip.frame_time_s = parse_number(reader, time_value);
  if (!(clip.frame_time_s >= kMinFrameTime_s && clip.frame_time_s <= kMaxFrameTime_s))
    reader.error(time_value.line, "Frame Time " + std::string(time_value.text) +
                                      " s is outside [0.0001, 60]");
  reader.rest_of_line();  // the frames start on the next line
}

void parse_frames(Reader& reader, BvhClip& clip) {
  const int64_t C = clip.num_channels;
  clip.values.clear();
  clip.values.reserve(static_cast<size_t>(std::min<int64_t>(clip.num_frames * C, 1 << 24)));
  for (int64_t f = 0; f < clip.num_frames; ++f) {
    const auto line = reader.next_nonblank_line();
    if (!line)
      reader.error(reader.line(), "truncated motion: Frames: " + std::to_string(clip.num_frames) +
                                      " but only " + std::to_string(f) + " frame lines");
    int64_t count = 0;
    std::string_view rest = line->text;
    while (!rest.empty()) {
      size_t end = 0;
      while (end < rest.size() && !is_space(rest[end])) ++end;
      if (count < C) clip.values.push_back(parse_number(reader, Word{rest.substr(0, end), line->line}));
      ++count;
      rest = Reader::trim(rest.substr(end));
    }
    if (count != C)
      reader.error(line->line, "channel count mismatch in frame " + std::to_string(f) +
                                   ": expected " + std::to_string(C) + " values, got " +
                                   std::to_string(count));
  }
  // Lines after the declared frames are ignored, as other readers do: real files have them
  // (assimp's Boxing_Toes.bvh declares 3069 frames and holds 3070 lines).
}

Vector3d axis_of(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXposition:
    case BvhChannel::kXrotation:
      return Vector3d::UnitX();
    case BvhChannel::kYposition:
    case BvhChannel::kYrotation:
      return Vector3d::UnitY();
    default:
      return Vector3d::UnitZ();
  }
}

bool is_rotation(BvhChannel c) {
  return c == BvhChannel::kXrotation || c == BvhChannel::kYrotation || c == BvhChannel::kZrotation;
}

}  // namespace

BvhClip bvh_parse(std::string_view text, const std::string& name) {
  BvhClip clip;
  clip.name = name;
  if (text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);  // UTF-8 byte order mark
  Reader reader(text, name);
  HierarchyParser(reader, clip).parse();
  parse_motion_header(reader, clip);
  parse_frames(reader, clip);
  return clip;
}

BvhClip bvh_read(const std::filesystem::path& path) {
  return bvh_parse(read_file_text(path), path.string());
}

std::optional<int> bvh_find_joint(const BvhClip& clip, std::string_view name) {
  for (size_t j = 0; j < clip.joints.size(); ++j)
    if (clip.joints[j].name == name) return static_cast<int>(j);
  return std::nullopt;
}

double bvh_frame_rate_hz(const BvhClip& clip) {
  const double rate_hz = 1.0 / clip.frame_time_s;
  const double whole_hz = std::round(rate_hz);
  return std::abs(rate_hz - whole_hz) <= 1e-5 * whole_hz ? whole_hz : rate_hz;
}

std::vector<Vector3d> bvh_fk_frame(const BvhClip& clip, int64_t f) {
  const double* values = clip.frame(f);
  const size_t J = clip.joints.size();
  std::vector<Vector3d> p(J);
  std::vector<Matrix3d> G(J);  // global rotation of every joint
  for (size_t j = 0; j < J; ++j) {
    const BvhJoint& joint = clip.joints[j];
    // local transform: translation t (offset + position channels), rotation R in listed order
    Vector3d t = joint.offset;
    Matrix3d R = Matrix3d::Identity();
    for (size_t k = 0; k < joint.channels.size(); ++k) {
      const double v = values[joint.first_channel + k];
      const BvhChannel c = joint.channels[k];
      if (is_rotation(c))
        R = R * Eigen::AngleAxisd(v * (std::numbers::pi / 180.0), axis_of(c)).toRotationMatrix();
      else
        t += v * axis_of(c);
    }
    if (joint.parent < 0) {
      p[j] = t;
      G[j] = R;
    } else {
      p[j] = p[joint.parent] + G[joint.parent] * t;
      G[j] = G[joint.parent] * R;
    }
  }
  return p;
}

}  // namespace umf
