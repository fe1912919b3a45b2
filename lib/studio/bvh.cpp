#include "bvh.h"

#include "core/file.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <fstream>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "core/error.h"

namespace ti::studio {

namespace {

using core::Error;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// ---------------------------------------------------------------------------------------------
// Text helpers

bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}
bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}
char lower(char c) {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size())
    return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (lower(a[i]) != lower(b[i]))
      return false;
  return true;
}

bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front()))
    s.remove_prefix(1);
  while (!s.empty() && is_space(s.back()))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_space(s[i]))
      ++i;
    const size_t b = i;
    while (i < s.size() && !is_space(s[i]))
      ++i;
    if (i > b)
      out.push_back(s.substr(b, i - b));
  }
  return out;
}

// `s` in quotes for a message: at most 40 characters, unprintable bytes as '?'.
std::string quote(std::string_view s) {
  std::string out = "'";
  for (size_t i = 0; i < s.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    out += (c >= 0x20 && c < 0x7f) ? static_cast<char>(c) : '?';
  }
  if (s.size() > 40)
    out += "...";
  return out + "'";
}

// For a decimal number that std::from_chars matched but found out of range: whether its
// magnitude is below 1 (so it underflowed rather than overflowed).
bool underflows(std::string_view s) {
  size_t i = 0;
  if (i < s.size() && s[i] == '-')
    ++i;
  long long int_digits = 0, leading_fraction_zeros = 0;
  bool nonzero = false;
  for (; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i)
    if (nonzero || s[i] != '0')
      nonzero = true, ++int_digits;
  if (i < s.size() && s[i] == '.') {
    for (++i; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i) {
      if (nonzero)
        continue;
      if (s[i] == '0')
        ++leading_fraction_zeros;
      else
        nonzero = true;
    }
  }
  long long exponent = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    const bool negative = i < s.size() && s[i] == '-';
    if (i < s.size() && (s[i] == '-' || s[i] == '+'))
      ++i;
    const auto r = std::from_chars(s.data() + i, s.data() + s.size(), exponent);
    if (r.ec == std::errc::result_out_of_range)
      exponent = LLONG_MAX / 4;
    if (negative)
      exponent = -exponent;
  }
  const long long magnitude =
      (int_digits > 0 ? int_digits - 1 : -(leading_fraction_zeros + 1)) + exponent;
  return magnitude < 0;
}

// Parses all of `s` as a decimal number (a leading '+' is allowed). Returns nullptr on success,
// otherwise what is wrong, to follow the quoted value in a message.
const char* parse_double(std::string_view s, double& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+') {
    ++b;
    if (b != e && (*b == '+' || *b == '-'))
      return " is not a number";
  }
  if (b == e)
    return " is not a number";
  const auto r = std::from_chars(b, e, out, std::chars_format::general);
  if (r.ec == std::errc::invalid_argument || r.ptr != e)
    return " is not a number";
  if (r.ec == std::errc::result_out_of_range) {
    if (!underflows(std::string_view(b, static_cast<size_t>(e - b))))
      return " is out of range";
    out = 0;  // below the smallest double: zero
  }
  if (!std::isfinite(out))
    return " is not finite";
  return nullptr;
}

const char* parse_int(std::string_view s, long long& out) {
  const char* b = s.data();
  const char* e = b + s.size();
  if (b != e && *b == '+')
    ++b;
  if (b == e)
    return " is not a whole number";
  const auto r = std::from_chars(b, e, out);
  if (r.ec == std::errc::invalid_argument || r.ptr != e)
    return " is not a whole number";
  if (r.ec == std::errc::result_out_of_range)
    return " is out of range";
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// Lexer: whitespace-separated tokens with line numbers, and whole lines.

class Lexer {
 public:
  struct Token {
    std::string_view text;  // empty at the end of the text
    int line = 0;
  };

  explicit Lexer(std::string_view text) : text_(text) {
    if (text_.starts_with("\xEF\xBB\xBF"))
      pos_ = 3;  // UTF-8 byte order mark
  }

  Token next() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (at_eol()) {
        consume_eol();
      } else {
        ++pos_;
      }
    }
    Token t;
    t.line = line_;
    const size_t b = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_]))
      ++pos_;
    t.text = text_.substr(b, pos_ - b);
    if (!t.text.empty())
      last_line_ = line_;
    return t;
  }

  // The rest of the current line, trimmed; stops before the line end.
  std::string_view rest_of_line() {
    const size_t b = pos_;
    while (pos_ < text_.size() && !at_eol())
      ++pos_;
    const std::string_view rest = trim(text_.substr(b, pos_ - b));
    if (!rest.empty())
      last_line_ = line_;
    return rest;
  }

  // Consumes one line end (LF, CR LF or CR) if there is one here.
  void consume_eol() {
    if (pos_ >= text_.size())
      return;
    if (text_[pos_] == '\r') {
      ++pos_;
      if (pos_ < text_.size() && text_[pos_] == '\n')
        ++pos_;
      ++line_;
    } else if (text_[pos_] == '\n') {
      ++pos_;
      ++line_;
    }
  }

  // The next line (without its end) and its number; false at the end of the text.
  bool next_line(std::string_view& line, int& number) {
    if (pos_ >= text_.size())
      return false;
    number = line_;
    const size_t b = pos_;
    while (pos_ < text_.size() && !at_eol())
      ++pos_;
    line = text_.substr(b, pos_ - b);
    consume_eol();
    return true;
  }

  // Whether only whitespace is left.
  bool only_space_left() const {
    for (size_t i = pos_; i < text_.size(); ++i)
      if (!is_space(text_[i]))
        return false;
    return true;
  }

  int last_line() const { return last_line_; }  // line of the last non-empty token or line
  void set_last_line(int line) { last_line_ = line; }
  size_t remaining() const { return text_.size() - pos_; }

 private:
  bool at_eol() const { return text_[pos_] == '\n' || text_[pos_] == '\r'; }

  std::string_view text_;
  size_t pos_ = 0;
  int line_ = 1;
  int last_line_ = 1;
};

// ---------------------------------------------------------------------------------------------
// Parser

class Parser {
 public:
  Parser(std::string_view text, std::string_view name) : lex_(text), name_(name) {}

  BvhClip parse() {
    BvhClip clip;
    clip.name = std::string(name_);
    parse_hierarchy(clip);
    parse_motion(clip);
    return clip;
  }

 private:
  [[noreturn]] void fail(int line, const std::string& message) const {
    throw Error(std::string(name_) + ":" + std::to_string(line) + ": " + message);
  }

  // The '{' opening a block, unless it ended the header line.
  void expect_open(bool brace_on_line, const std::string& what) {
    if (brace_on_line)
      return;
    const Lexer::Token b = lex_.next();
    if (b.text.empty())
      fail(lex_.last_line(), "the file ends after " + what + " (expected '{')");
    if (b.text != "{")
      fail(b.line, "expected '{' after " + what + ", found " + quote(b.text));
  }

  // ROOT or JOINT: the name is the rest of the line (it may contain spaces: "Bip01 L Thigh").
  int open_joint(BvhClip& clip, int parent, int line, std::string_view keyword) {
    std::string_view name = lex_.rest_of_line();
    bool brace = false;
    if (name.ends_with('{')) {
      name = trim(name.substr(0, name.size() - 1));
      brace = true;
    }
    if (name.empty() && lex_.only_space_left())
      fail(line, "the file ends after " + std::string(keyword) + " (it is truncated)");
    if (name.empty())
      fail(line, std::string(keyword) + " without a name");
    if (name.find_first_of("{}") != std::string_view::npos)
      fail(line, std::string(keyword) + " name " + quote(name) + " contains a brace");
    const auto [it, inserted] = name_lines_.emplace(std::string(name), line);
    if (!inserted)
      fail(line, "joint name " + quote(name) + " repeats (first at line " +
                     std::to_string(it->second) + ")");
    BvhJoint j;
    j.name = std::string(name);
    j.parent = parent;
    j.first_channel = clip.channel_count;
    clip.joints.push_back(std::move(j));
    expect_open(brace, std::string(keyword) + " " + quote(name));
    return static_cast<int>(clip.joints.size()) - 1;
  }

  Vector3d parse_offset(int line, const std::string& where) {
    const std::vector<std::string_view> v = split(lex_.rest_of_line());
    if (v.size() != 3)
      fail(line, "OFFSET of " + where + " has " + std::to_string(v.size()) + " values, expected 3");
    Vector3d out;
    for (int i = 0; i < 3; ++i)
      if (const char* err = parse_double(v[i], out[i]))
        fail(line, "OFFSET of " + where + ": " + quote(v[i]) + err);
    return out;
  }

  void parse_channels(BvhClip& clip, BvhJoint& joint, int line) {
    const std::vector<std::string_view> v = split(lex_.rest_of_line());
    const std::string where = "joint " + quote(joint.name);
    if (v.empty())
      fail(line, "CHANNELS of " + where + " without a count");
    long long count = 0;
    if (const char* err = parse_int(v[0], count))
      fail(line, "CHANNELS count of " + where + " " + quote(v[0]) + err);
    if (count < 0)
      fail(line, "CHANNELS count of " + where + " is negative");
    if (count != static_cast<long long>(v.size()) - 1)
      fail(line, "CHANNELS of " + where + " declares " + std::to_string(count) +
                     " channels but lists " + std::to_string(v.size() - 1));
    static constexpr std::pair<std::string_view, BvhChannel> kNames[] = {
        {"Xposition", BvhChannel::kXposition}, {"Yposition", BvhChannel::kYposition},
        {"Zposition", BvhChannel::kZposition}, {"Xrotation", BvhChannel::kXrotation},
        {"Yrotation", BvhChannel::kYrotation}, {"Zrotation", BvhChannel::kZrotation}};
    joint.channels.clear();
    for (size_t i = 1; i < v.size(); ++i) {
      const auto it = std::find_if(std::begin(kNames), std::end(kNames),
                                   [&](const auto& n) { return iequals(n.first, v[i]); });
      if (it == std::end(kNames))
        fail(line, "unknown channel " + quote(v[i]) + " in " + where +
                       " (expected Xposition, Yposition, Zposition, Xrotation, Yrotation or "
                       "Zrotation)");
      joint.channels.push_back(it->second);
    }
    joint.first_channel = clip.channel_count;
    clip.channel_count += static_cast<int>(count);
  }

  void parse_hierarchy(BvhClip& clip) {
    Lexer::Token t = lex_.next();
    if (t.text.empty())
      fail(1, "empty file (expected HIERARCHY)");
    if (!iequals(t.text, "HIERARCHY"))
      fail(t.line, "expected HIERARCHY, found " + quote(t.text));
    t = lex_.next();
    if (t.text.empty() || iequals(t.text, "MOTION"))
      fail(t.text.empty() ? lex_.last_line() : t.line, "the HIERARCHY has no ROOT (no joints)");
    if (!iequals(t.text, "ROOT"))
      fail(t.line, "expected ROOT, found " + quote(t.text));

    struct Open {
      int joint;
      bool end_site;
      bool has_offset = false;
      bool has_channels = false;
    };
    std::vector<Open> stack;
    stack.push_back({open_joint(clip, -1, t.line, "ROOT"), false});
    while (!stack.empty()) {
      t = lex_.next();
      Open& top = stack.back();
      BvhJoint& joint = clip.joints[top.joint];
      const std::string where =
          top.end_site ? "the End Site of " + quote(joint.name) : "joint " + quote(joint.name);
      if (t.text.empty())
        fail(lex_.last_line(),
             "the file ends inside " + where + " (unbalanced braces: a '}' is missing)");
      if (t.text == "}") {
        if (!top.has_offset)
          fail(t.line, where + " has no OFFSET");
        stack.pop_back();
      } else if (iequals(t.text, "OFFSET")) {
        if (top.has_offset)
          fail(t.line, "a second OFFSET in " + where);
        const Vector3d offset = parse_offset(t.line, where);
        top.has_offset = true;
        if (!top.end_site)
          joint.offset = offset;
        else if (!joint.end_site)
          joint.end_site = offset;  // several End Sites: the first counts
      } else if (iequals(t.text, "CHANNELS")) {
        if (top.end_site)
          fail(t.line, "CHANNELS in " + where + " (an End Site has none)");
        if (top.has_channels)
          fail(t.line, "a second CHANNELS in " + where);
        top.has_channels = true;
        parse_channels(clip, joint, t.line);
      } else if (iequals(t.text, "JOINT")) {
        if (top.end_site)
          fail(t.line, "JOINT inside " + where);
        const int parent = top.joint;
        const int j = open_joint(clip, parent, t.line, "JOINT");
        stack.push_back({j, false});  // `top` and `joint` are invalid from here
      } else if (iequals(t.text, "End")) {
        if (top.end_site)
          fail(t.line, "End Site inside " + where);
        const int line = t.line;
        const int j = top.joint;
        std::vector<std::string_view> rest = split(lex_.rest_of_line());
        if (rest.empty()) {
          const Lexer::Token s = lex_.next();
          if (!s.text.empty())
            rest.push_back(s.text);
        }
        bool brace = false;
        if (!rest.empty() && rest.back() != "{" && rest.back().ends_with('{') &&
            rest.back().size() > 1) {
          rest.back().remove_suffix(1);
          rest.push_back("{");
        }
        if (rest.size() == 2 && rest[1] == "{") {
          brace = true;
          rest.pop_back();
        }
        if (rest.size() != 1 || !iequals(rest[0], "Site"))
          fail(line, "expected 'End Site' in " + where);
        expect_open(brace, "End Site");
        stack.push_back({j, true});
      } else if (iequals(t.text, "ROOT")) {
        fail(t.line, "ROOT inside " + where +
                         " (unbalanced braces: a '}' is missing, or the file has several "
                         "skeletons, which is not supported)");
      } else if (iequals(t.text, "MOTION")) {
        fail(t.line, "MOTION inside " + where + " (unbalanced braces: a '}' is missing)");
      } else {
        fail(t.line, "unexpected " + quote(t.text) + " in " + where);
      }
    }

    t = lex_.next();
    if (t.text.empty())
      fail(lex_.last_line(), "no MOTION section after the HIERARCHY");
    if (t.text == "}")
      fail(t.line, "unbalanced braces: a '}' after the end of the ROOT joint");
    if (iequals(t.text, "ROOT"))
      fail(t.line, "a second ROOT: files with several skeletons are not supported");
    if (!iequals(t.text, "MOTION"))
      fail(t.line, "expected MOTION after the HIERARCHY, found " + quote(t.text));
    motion_line_ = t.line;
  }

  // Matches "<word> [<word>...] : <value>" (case-insensitive words, any blanks).
  static bool match_header(std::string_view line, std::initializer_list<std::string_view> words,
                           std::string_view& value) {
    for (std::string_view w : words) {
      line = trim(line);
      if (!istarts_with(line, w))
        return false;
      line.remove_prefix(w.size());
    }
    line = trim(line);
    if (line.empty() || line.front() != ':')
      return false;
    value = trim(line.substr(1));
    return true;
  }

  void parse_motion(BvhClip& clip) {
    const std::string_view after = lex_.rest_of_line();
    if (!after.empty())
      fail(motion_line_, "unexpected " + quote(after) + " after MOTION");
    lex_.consume_eol();

    std::string_view line;
    int number = 0;
    auto next_nonempty = [&]() {
      while (lex_.next_line(line, number)) {
        line = trim(line);
        if (!line.empty()) {
          lex_.set_last_line(number);
          return true;
        }
      }
      return false;
    };

    std::string_view value;
    if (!next_nonempty())
      fail(lex_.last_line(), "MOTION without a 'Frames:' line");
    if (!match_header(line, {"Frames"}, value))
      fail(number, "expected 'Frames: <count>', found " + quote(line));
    long long frames = 0;
    if (const char* err = parse_int(value, frames))
      fail(number, "Frames: " + quote(value) + err);
    if (frames < 0)
      fail(number, "Frames: " + std::to_string(frames) + " is negative");
    if (frames > INT_MAX)
      fail(number, "Frames: " + std::to_string(frames) + " is too large");
    const int frames_line = number;

    if (!next_nonempty())
      fail(lex_.last_line(), "MOTION without a 'Frame Time:' line");
    if (!match_header(line, {"Frame", "Time"}, value))
      fail(number, "expected 'Frame Time: <seconds>', found " + quote(line));
    double frame_time = 0;
    if (const char* err = parse_double(value, frame_time))
      fail(number, "Frame Time: " + quote(value) + err);
    if (!(frame_time > 0))
      fail(number, "Frame Time: " + std::string(value) + " must be positive");

    clip.frame_count = static_cast<int>(frames);
    clip.frame_time_s = frame_time;
    const int channels = clip.channel_count;
    if (channels == 0 && frames > 0)
      fail(frames_line, "the HIERARCHY declares no channels, so there is no motion for Frames: " +
                            std::to_string(frames));
    // Never trust the count for the allocation: a value takes at least two characters.
    if (channels > 0) {
      const size_t fit = lex_.remaining() / (2 * static_cast<size_t>(channels)) + 1;
      clip.values.reserve(std::min(static_cast<size_t>(frames), fit) *
                          static_cast<size_t>(channels));
    }

    int found = 0;
    while (next_nonempty()) {
      if (found == frames)
        fail(number,
             "more frame lines than the " + std::to_string(frames) + " declared by 'Frames:'");
      const char* p = line.data();
      const char* e = p + line.size();
      int n = 0;
      while (true) {
        while (p < e && is_blank(*p))
          ++p;
        if (p == e)
          break;
        const char* b = p;
        while (p < e && !is_blank(*p))
          ++p;
        if (n < channels) {
          const std::string_view token(b, static_cast<size_t>(p - b));
          double v = 0;
          if (const char* err = parse_double(token, v))
            fail(number, "frame " + std::to_string(found) + ", value " + std::to_string(n + 1) +
                             ": " + quote(token) + err);
          clip.values.push_back(v);
        }
        ++n;
      }
      if (n != channels) {
        std::string message = "frame " + std::to_string(found) + " has " + std::to_string(n) +
                              " values, the hierarchy declares " + std::to_string(channels) +
                              " channels";
        if (n < channels && lex_.only_space_left())
          message += " (the file ends here: it is truncated, " + std::to_string(found) + " of " +
                     std::to_string(frames) + " frames are complete)";
        fail(number, message);
      }
      ++found;
    }
    if (found < frames)
      fail(lex_.last_line(), "the file is truncated: " + std::to_string(found) +
                                 " frames found, 'Frames:' declares " + std::to_string(frames));
  }

  Lexer lex_;
  std::string_view name_;
  std::unordered_map<std::string, int> name_lines_;
  int motion_line_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Forward kinematics

void check_clip(const BvhClip& clip) {
  const std::string what = "BVH clip " + quote(clip.name) + ": ";
  if (clip.joints.empty())
    throw Error(what + "no joints");
  if (clip.channel_count < 0 || clip.frame_count < 0)
    throw Error(what + "negative channel or frame count");
  for (size_t i = 0; i < clip.joints.size(); ++i) {
    const BvhJoint& j = clip.joints[i];
    const int parent = j.parent;
    if (i == 0 ? parent != -1 : (parent < 0 || parent >= static_cast<int>(i)))
      throw Error(what + "joint " + quote(j.name) + " has parent " + std::to_string(parent) +
                  " (parents must precede children, the root being first)");
    if (j.first_channel < 0 ||
        j.first_channel + static_cast<long long>(j.channels.size()) > clip.channel_count)
      throw Error(what + "the channels of joint " + quote(j.name) + " are out of range");
  }
  if (clip.values.size() !=
      static_cast<size_t>(clip.frame_count) * static_cast<size_t>(clip.channel_count))
    throw Error(what + std::to_string(clip.values.size()) + " values for " +
                std::to_string(clip.frame_count) + " frames of " +
                std::to_string(clip.channel_count) + " channels");
}

Matrix3d axis_rotation(int axis, double degrees) {
  const double a = degrees * kRadPerDeg;
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d r;
  if (axis == 0)
    r << 1, 0, 0, 0, c, -s, 0, s, c;
  else if (axis == 1)
    r << c, 0, s, 0, 1, 0, -s, 0, c;
  else
    r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// `values`: one frame's values, or nullptr for the rest pose. The clip must be checked.
std::vector<Eigen::Isometry3d> transforms(const BvhClip& clip, const double* values) {
  std::vector<Eigen::Isometry3d> g(clip.joints.size());
  for (size_t i = 0; i < clip.joints.size(); ++i) {
    const BvhJoint& j = clip.joints[i];
    Vector3d t = j.offset;
    Matrix3d r = Matrix3d::Identity();
    if (values) {
      for (size_t k = 0; k < j.channels.size(); ++k) {
        const double v = values[j.first_channel + k];
        const int c = static_cast<int>(j.channels[k]);
        if (c < 3)
          t[c] += v;
        else
          r = r * axis_rotation(c - 3, v);
      }
    }
    Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
    local.linear() = r;
    local.translation() = t;
    g[i] = j.parent < 0 ? local : g[j.parent] * local;
  }
  return g;
}

bool is_rotation(BvhChannel c) {
  return c == BvhChannel::kXrotation || c == BvhChannel::kYrotation || c == BvhChannel::kZrotation;
}

// Rest height (max y - min y over joints and end sites) and lowest point, in file units.
std::pair<double, double> rest_height_and_lowest(const BvhClip& clip) {
  const std::vector<Eigen::Isometry3d> rest = transforms(clip, nullptr);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (size_t i = 0; i < rest.size(); ++i) {
    const double y = rest[i].translation().y();
    lo = std::min(lo, y);
    hi = std::max(hi, y);
    if (clip.joints[i].end_site) {
      const double ye = (rest[i] * *clip.joints[i].end_site).y();
      lo = std::min(lo, ye);
      hi = std::max(hi, ye);
    }
  }
  return {hi - lo, lo};
}

// ---------------------------------------------------------------------------------------------
// Naming schemes. Names are compared normalized: see normalize_joint_name(). In a scheme's
// names, "<Side>" stands for Left/Right and "<s>" for l/r, for the links with a side.

struct SchemeLink {
  const char* link;  // a performer link, without "_l"/"_r" for the sided ones
  std::vector<const char*> names;
};

struct Scheme {
  const char* name;
  std::vector<const char*> all_of;  // the file must have all of these (left side)
  std::vector<const char*> any_of;  // ... and one of these, when not empty
  std::vector<SchemeLink> links;
};

const std::vector<Scheme>& schemes() {
  static const std::vector<Scheme> kSchemes = {
      {"cmu-cgspeed",
       {"LeftHip", "LeftKnee", "LeftShoulder", "LeftElbow"},
       {"LHipJoint", "lowerback", "LeftCollar", "lowerneck"},
       {{"pelvis", {"Hips"}},
        {"spine", {"lowerback"}},
        {"chest", {"Chest", "Chest2"}},
        {"neck", {"lowerneck", "Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Shoulder"}},
        {"forearm", {"<Side>Elbow"}},
        {"hand", {"<Side>Wrist"}},
        {"thigh", {"<Side>Hip"}},
        {"shin", {"<Side>Knee"}},
        {"foot", {"<Side>Ankle"}}}},
      {"cmu",
       {"LeftUpLeg", "LeftArm"},
       {"LHipJoint", "LowerBack"},
       {{"pelvis", {"Hips"}},
        {"spine", {"LowerBack"}},
        {"chest", {"Spine", "Spine1"}},
        {"neck", {"Neck", "Neck1"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Arm"}},
        {"forearm", {"<Side>ForeArm"}},
        {"hand", {"<Side>Hand"}},
        {"thigh", {"<Side>UpLeg"}},
        {"shin", {"<Side>Leg"}},
        {"foot", {"<Side>Foot"}}}},
      {"mixamo",
       {"LeftUpLeg", "LeftArm"},
       {},
       {{"pelvis", {"Hips"}},
        {"spine", {"Spine"}},
        {"chest", {"Spine1", "Spine2"}},
        {"neck", {"Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<Side>Arm"}},
        {"forearm", {"<Side>ForeArm"}},
        {"hand", {"<Side>Hand"}},
        {"thigh", {"<Side>UpLeg"}},
        {"shin", {"<Side>Leg"}},
        {"foot", {"<Side>Foot"}}}},
      {"daz",
       {},
       {"lShldr", "lShldrBend"},
       {{"pelvis", {"hip", "pelvis", "hips"}},
        {"spine", {"abdomen", "abdomenLower", "abdomen1"}},
        {"chest", {"chest", "chestLower", "abdomen2", "chestUpper"}},
        {"neck", {"neck", "neckLower"}},
        {"head", {"head"}},
        {"upper_arm", {"<s>Shldr", "<s>ShldrBend"}},
        {"forearm", {"<s>ForeArm", "<s>ForearmBend"}},
        {"hand", {"<s>Hand"}},
        {"thigh", {"<s>Thigh", "<s>ThighBend"}},
        {"shin", {"<s>Shin"}},
        {"foot", {"<s>Foot"}}}},
      {"biped",
       {"L UpperArm", "L Calf"},
       {},
       {{"pelvis", {"Pelvis", "Bip01"}},
        {"spine", {"Spine"}},
        {"chest", {"Spine1", "Spine2"}},
        {"neck", {"Neck"}},
        {"head", {"Head"}},
        {"upper_arm", {"<s> UpperArm"}},
        {"forearm", {"<s> Forearm"}},
        {"hand", {"<s> Hand"}},
        {"thigh", {"<s> Thigh"}},
        {"shin", {"<s> Calf"}},
        {"foot", {"<s> Foot"}}}},
      {"generic",
       {},
       {},
       {{"pelvis", {"Hips", "Hip", "Pelvis"}},
        {"spine", {"Spine", "Abdomen", "LowerBack", "Spine_01", "Torso"}},
        {"chest", {"Chest", "UpperChest", "Spine2", "Spine_02", "Spine1", "Chest2", "Thorax"}},
        {"neck", {"Neck", "LowerNeck", "Neck_01", "Neck1"}},
        {"head", {"Head"}},
        {"upper_arm",
         {"<Side>UpperArm", "<Side>Arm", "UpperArm_<s>", "<s>UpperArm", "<s>Shldr",
          "<Side>Shoulder", "<s>Arm", "<s>Shoulder"}},
        {"forearm",
         {"<Side>ForeArm", "<Side>LowerArm", "LowerArm_<s>", "ForeArm_<s>", "<s>ForeArm",
          "<Side>Elbow", "<s>Elbow"}},
        {"hand", {"<Side>Hand", "Hand_<s>", "<s>Hand", "<Side>Wrist", "<s>Wrist"}},
        {"thigh",
         {"<Side>UpLeg", "<Side>UpperLeg", "<Side>Thigh", "Thigh_<s>", "UpperLeg_<s>", "<s>Thigh",
          "<Side>Hip", "<s>Hip"}},
        {"shin",
         {"<Side>Leg", "<Side>LowerLeg", "<Side>Shin", "<Side>Calf", "Calf_<s>", "Shin_<s>",
          "LowerLeg_<s>", "<s>Shin", "<s>Calf", "<Side>Knee", "<s>Knee"}},
        {"foot", {"<Side>Foot", "Foot_<s>", "<s>Foot", "<Side>Ankle", "<s>Ankle"}}}},
  };
  return kSchemes;
}

std::string replace_all(std::string s, std::string_view from, std::string_view to) {
  for (size_t i = s.find(from); i != std::string::npos; i = s.find(from, i + to.size()))
    s.replace(i, from.size(), to);
  return s;
}

std::string expand(std::string_view name, bool left) {
  std::string s(name);
  s = replace_all(std::move(s), "<Side>", left ? "Left" : "Right");
  return replace_all(std::move(s), "<s>", left ? "l" : "r");
}

// Candidate names (as written) for target link `link` in `scheme`; empty if it has none.
std::vector<std::string> candidates(const Scheme& scheme, std::string_view link) {
  std::string_view base = link;
  bool left = true;
  if (link.ends_with("_l") || link.ends_with("_r")) {
    base = link.substr(0, link.size() - 2);
    left = link.ends_with("_l");
  }
  for (const SchemeLink& l : scheme.links) {
    if (base != l.link)
      continue;
    const bool sided = base != link;
    std::vector<std::string> out;
    for (const char* n : l.names) {
      const bool templated = std::string_view(n).find('<') != std::string_view::npos;
      if (templated != sided)
        continue;
      out.push_back(expand(n, left));
    }
    return out;
  }
  return {};
}

}  // namespace

// Lower case, without a namespace ("mixamorig:", "Character1:"), a "mixamorig" or "Bip01 "
// prefix, and separators (space, '_', '-', ':', '.').
std::string normalize_joint_name(std::string_view raw) {
  const size_t colon = raw.rfind(':');
  if (colon != std::string_view::npos && colon + 1 < raw.size())
    raw.remove_prefix(colon + 1);
  std::string s;
  for (char c : raw)
    s += lower(c);
  if (s.starts_with("mixamorig") && s.size() > 9)
    s.erase(0, 9);
  if (s.starts_with("bip")) {
    size_t i = 3;
    while (i < s.size() && s[i] >= '0' && s[i] <= '9')
      ++i;
    if (i > 3 && i + 1 < s.size() && (s[i] == ' ' || s[i] == '_' || s[i] == '-'))
      s.erase(0, i + 1);
  }
  std::string out;
  for (char c : s)
    if (c != ' ' && c != '_' && c != '-' && c != ':' && c != '.' && !is_space(c))
      out += c;
  return out;
}

// ---------------------------------------------------------------------------------------------
// BvhClip

int BvhClip::find(std::string_view joint_name) const {
  for (size_t i = 0; i < joints.size(); ++i)
    if (joints[i].name == joint_name)
      return static_cast<int>(i);
  return -1;
}

std::vector<Eigen::Isometry3d> BvhClip::global_transforms(int frame) const {
  check_clip(*this);
  if (frame < 0 || frame >= frame_count)
    throw Error("BVH clip " + quote(name) + ": frame " + std::to_string(frame) +
                " out of range [0, " + std::to_string(frame_count) + ")");
  return transforms(*this, values.data() + static_cast<size_t>(frame) * channel_count);
}

std::vector<Eigen::Isometry3d> BvhClip::rest_transforms() const {
  check_clip(*this);
  return transforms(*this, nullptr);
}

BvhClip parse_bvh(std::string_view text, std::string_view name) {
  return Parser(text, name).parse();
}

BvhClip load_bvh(const std::filesystem::path& path) {
  return parse_bvh(core::read_file(path, "BVH file"), path.string());
}

// ---------------------------------------------------------------------------------------------
// Units

double metres_per_unit(BvhUnit unit) {
  switch (unit) {
    case BvhUnit::kMetre:
      return 1.0;
    case BvhUnit::kCentimetre:
      return 0.01;
    case BvhUnit::kMillimetre:
      return 0.001;
    case BvhUnit::kInch:
      return 0.0254;
    case BvhUnit::kFoot:
      return 0.3048;
    case BvhUnit::kCmu:
      return 0.0254 / 0.45;
    case BvhUnit::kAuto:
      break;
  }
  throw Error("metres_per_unit: BvhUnit::kAuto has no size (call detect_unit first)");
}

std::string_view unit_name(BvhUnit unit) {
  switch (unit) {
    case BvhUnit::kMetre:
      return "m";
    case BvhUnit::kCentimetre:
      return "cm";
    case BvhUnit::kMillimetre:
      return "mm";
    case BvhUnit::kInch:
      return "inch";
    case BvhUnit::kFoot:
      return "foot";
    case BvhUnit::kCmu:
      return "cmu";
    case BvhUnit::kAuto:
      return "auto";
  }
  return "auto";
}

BvhUnit detect_unit(const BvhClip& clip) {
  check_clip(clip);
  const double height = rest_height_and_lowest(clip).first;
  static constexpr BvhUnit kOrder[] = {BvhUnit::kMetre, BvhUnit::kCentimetre, BvhUnit::kMillimetre,
                                       BvhUnit::kInch,  BvhUnit::kCmu,        BvhUnit::kFoot};
  for (BvhUnit u : kOrder) {
    const double m = height * metres_per_unit(u);
    if (m >= 1.2 && m <= 2.2)
      return u;
  }
  throw Error("BVH clip " + quote(clip.name) + ": the rest pose is " + std::to_string(height) +
              " file units tall, which is not an adult's height (1.2 to 2.2 m) in m, cm, mm, "
              "inch, cmu or foot; set the unit (BvhOptions::unit)");
}

// ---------------------------------------------------------------------------------------------
// BvhMotion

namespace {

Matrix3d gram_schmidt(const Vector3d& primary, const Vector3d& secondary) {
  const Vector3d p = primary.normalized();
  const Vector3d s = (secondary - secondary.dot(p) * p).normalized();
  Matrix3d f;
  f.col(0) = p;
  f.col(1) = s;
  f.col(2) = p.cross(s);
  return f;
}

bool is_descendant(const BvhClip& clip, int k, int j) {
  for (; k >= 0; k = clip.joints[k].parent)
    if (k == j)
      return true;
  return false;
}

}  // namespace

BvhMotion::BvhMotion(BvhClip clip, core::Skeleton target, BvhOptions options)
    : clip_(std::move(clip)), target_(std::move(target)), options_(std::move(options)) {
  target_.validate();
  check_clip(clip_);
  const std::string what = clip_.name.empty() ? std::string("BVH") : clip_.name;
  if (clip_.frame_count < 1)
    throw Error(what + ": the clip has no frames");
  if (!(clip_.frame_time_s > 0) || !std::isfinite(clip_.frame_time_s))
    throw Error(what + ": the frame time is not positive");
  unit_ = options_.unit == BvhUnit::kAuto ? detect_unit(clip_) : options_.unit;
  const double metres = metres_per_unit(unit_);
  const int nj = static_cast<int>(clip_.joints.size());
  const int nl = target_.size();

  // --- Name mapping
  std::unordered_map<std::string, int> by_name;
  for (int j = 0; j < nj; ++j)
    by_name.emplace(normalize_joint_name(clip_.joints[j].name), j);
  auto has = [&](const char* n) { return by_name.count(normalize_joint_name(n)) > 0; };
  static constexpr const char* kRequired[] = {"pelvis",      "thigh_l",   "thigh_r",
                                              "shin_l",      "shin_r",    "upper_arm_l",
                                              "upper_arm_r", "forearm_l", "forearm_r"};
  // Missing required links of a mapping (names), "head or neck" included.
  auto missing_links = [&](const std::vector<int>& m) {
    std::vector<std::string> missing;
    for (int l = 0; l < nl; ++l) {
      const std::string& n = target_.links[l].name;
      const bool required =
          l == 0 || std::find(std::begin(kRequired), std::end(kRequired), n) != std::end(kRequired);
      if (required && m[l] < 0)
        missing.push_back(n);
    }
    const int head = target_.find("head"), neck = target_.find("neck");
    if ((head >= 0 || neck >= 0) && (head < 0 || m[head] < 0) && (neck < 0 || m[neck] < 0))
      missing.push_back("head or neck");
    return missing;
  };
  std::vector<std::string> best_missing;
  bool found = false;
  for (const Scheme& scheme : schemes()) {
    if (!std::all_of(scheme.all_of.begin(), scheme.all_of.end(), has))
      continue;
    if (!scheme.any_of.empty() && std::none_of(scheme.any_of.begin(), scheme.any_of.end(), has))
      continue;
    std::vector<int> m(nl, -1);
    std::vector<bool> used(nj, false);
    for (int l = 0; l < nl; ++l) {
      for (const std::string& c : candidates(scheme, target_.links[l].name)) {
        const auto it = by_name.find(normalize_joint_name(c));
        if (it != by_name.end() && !used[it->second]) {
          m[l] = it->second;
          used[it->second] = true;
          break;
        }
      }
    }
    std::vector<std::string> missing = missing_links(m);
    if (missing.empty()) {
      scheme_ = scheme.name;
      mapping_ = std::move(m);
      found = true;
      break;
    }
    if (best_missing.empty() || missing.size() < best_missing.size())
      best_missing = std::move(missing);
  }
  if (!found) {
    std::string message = what + ": cannot map the BVH skeleton onto the target, no joint for ";
    for (size_t i = 0; i < best_missing.size(); ++i) {
      const std::string& link = best_missing[i];
      message += (i ? "; " : "") + link + " (tried ";
      std::vector<std::string> tried;
      const std::vector<std::string> links = link == "head or neck"
                                                 ? std::vector<std::string>{"head", "neck"}
                                                 : std::vector<std::string>{link};
      for (const std::string& l : links)
        for (const Scheme& s : schemes())
          for (const std::string& c : candidates(s, l))
            if (std::find(tried.begin(), tried.end(), c) == tried.end())
              tried.push_back(c);
      for (size_t k = 0; k < tried.size(); ++k)
        message += (k ? ", " : "") + tried[k];
      message += ")";
    }
    message += ". The file's joints are: ";
    for (int j = 0; j < nj; ++j)
      message += (j ? ", " : "") + clip_.joints[j].name;
    message += " (known naming schemes: docs/bvh.md)";
    throw Error(message);
  }

  // --- Rest pose of the BVH skeleton (rest global rotations are the identity)
  const std::vector<Eigen::Isometry3d> rest = transforms(clip_, nullptr);
  const double rest_height = rest_height_and_lowest(clip_).first;
  const double eps = 1e-4 * std::max(rest_height, 1e-12);
  std::vector<int> first_child(nj, -1);
  for (int j = nj - 1; j > 0; --j)
    first_child[clip_.joints[j].parent] = j;
  auto position = [&](int j) -> Vector3d { return rest[j].translation(); };
  // A link's tip in the BVH: joint `joint`, or its End Site.
  struct Tip {
    int joint = -1;
    bool end_site = false;
    Vector3d at(const BvhClip& c, const std::vector<Eigen::Isometry3d>& g) const {
      return end_site ? Vector3d(g[joint] * *c.joints[joint].end_site) : g[joint].translation();
    }
  };
  // From joint k down its first children: the first point far enough from joint j.
  auto tip_from = [&](int k, int j) -> std::optional<Tip> {
    while (true) {
      if ((position(k) - position(j)).norm() > eps)
        return Tip{k, false};
      if (first_child[k] >= 0) {
        k = first_child[k];
        continue;
      }
      if (clip_.joints[k].end_site && (Tip{k, true}.at(clip_, rest) - position(j)).norm() > eps)
        return Tip{k, true};
      return std::nullopt;
    }
  };

  // --- Facing: the BVH rest pose's forward, from its hips
  const Vector3d up = Vector3d::UnitY(), forward = Vector3d::UnitZ();
  Vector3d bvh_forward = forward;
  static constexpr std::pair<const char*, const char*> kSides[] = {{"thigh_l", "thigh_r"},
                                                                   {"upper_arm_l", "upper_arm_r"}};
  for (const auto& [left, right] : kSides) {
    const int l = target_.find(left), r = target_.find(right);
    if (l < 0 || r < 0 || mapping_[l] < 0 || mapping_[r] < 0)
      continue;
    Vector3d lateral = position(mapping_[l]) - position(mapping_[r]);
    lateral.y() = 0;
    if (lateral.norm() <= eps)
      continue;
    bvh_forward = lateral.normalized().cross(up).normalized();
    break;
  }
  facing_ = Quaterniond(Eigen::AngleAxisd(-std::atan2(bvh_forward.x(), bvh_forward.z()), up));

  // --- Rest alignment per mapped link
  alignment_.assign(nl, Quaterniond::Identity());
  std::vector<std::optional<Tip>> tips(nl);
  for (int l = 0; l < nl; ++l) {
    const int j = mapping_[l];
    if (j < 0)
      continue;
    std::optional<Tip>& tip = tips[l];
    for (int c = l + 1; c < nl && !tip; ++c) {
      const int k = mapping_[c];
      if (target_.links[c].parent != l || k < 0 || k == j || !is_descendant(clip_, k, j))
        continue;
      tip = tip_from(k, j);
    }
    if (!tip)
      tip = tip_from(j, j);
    if (!tip) {
      alignment_[l] = facing_.conjugate();  // no direction: keep the target's rest orientation
      continue;
    }
    const Vector3d bvh_axis = (tip->at(clip_, rest) - position(j)).normalized();
    const Vector3d target_axis = target_.links[l].axis_rest();
    const bool along_forward =
        std::abs(target_axis.dot(forward)) > 0.9 || std::abs(bvh_axis.dot(bvh_forward)) > 0.9;
    const Matrix3d f_bvh = gram_schmidt(bvh_axis, along_forward ? up : bvh_forward);
    const Matrix3d f_target = gram_schmidt(target_axis, along_forward ? up : forward);
    alignment_[l] = Quaterniond(Matrix3d(f_bvh * f_target.transpose())).normalized();
  }

  // --- T-pose: frame 0 with every non-root rotation channel at zero (mod 360)
  first_frame_ = 0;
  if (options_.skip_t_pose && clip_.frame_count > 1) {
    std::vector<int> rotation_channels;
    for (int j = 1; j < nj; ++j)
      for (size_t k = 0; k < clip_.joints[j].channels.size(); ++k)
        if (is_rotation(clip_.joints[j].channels[k]))
          rotation_channels.push_back(clip_.joints[j].first_channel + static_cast<int>(k));
    const double* f0 = clip_.values.data();
    const bool zero = std::all_of(rotation_channels.begin(), rotation_channels.end(), [&](int c) {
      return std::abs(std::remainder(f0[c], 360.0)) <= 1;
    });
    bool moves = false;
    for (int f = 1; f < clip_.frame_count && zero && !moves; ++f) {
      const double* v = f0 + static_cast<size_t>(f) * clip_.channel_count;
      for (int c : rotation_channels)
        if (std::abs(std::remainder(v[c] - f0[c], 360.0)) > 10) {
          moves = true;
          break;
        }
    }
    if (!rotation_channels.empty() && zero && moves)
      first_frame_ = 1;
  }

  // --- Per-frame globals and root positions
  const int root_joint = mapping_[0];
  const int nf = clip_.frame_count;
  frame_globals_.resize(static_cast<size_t>(nf) * nl);
  frame_root_.resize(nf);
  std::vector<Vector3d> bvh_root(nf);
  // The lowest of the BVH points the target follows (mapped joints and their tips), file units.
  auto bvh_low_of = [&](const std::vector<Eigen::Isometry3d>& g) {
    double low = std::numeric_limits<double>::infinity();
    for (int l = 0; l < nl; ++l) {
      if (mapping_[l] < 0)
        continue;
      low = std::min(low, g[mapping_[l]].translation().y());
      if (tips[l])
        low = std::min(low, tips[l]->at(clip_, g).y());
    }
    return low;
  };
  std::vector<double> bvh_low(nf);
  for (int f = 0; f < nf; ++f) {
    const std::vector<Eigen::Isometry3d> g =
        transforms(clip_, clip_.values.data() + static_cast<size_t>(f) * clip_.channel_count);
    Quaterniond* out = frame_globals_.data() + static_cast<size_t>(f) * nl;
    for (int l = 0; l < nl; ++l) {
      const int j = mapping_[l];
      out[l] = j >= 0 ? (facing_ * Quaterniond(g[j].linear()) * alignment_[l]).normalized()
                      : out[target_.links[l].parent];
    }
    bvh_root[f] = g[root_joint].translation();
    bvh_low[f] = bvh_low_of(g);
  }
  // The BVH floor: the height those points are at or below in a tenth of the frames (T-pose
  // excluded). A low percentile rather than the minimum, so that a toe dipping in a few frames
  // does not lift the whole clip; robust to jumps (most frames have a foot down).
  std::vector<double> lows(bvh_low.begin() + first_frame_, bvh_low.end());
  const auto tenth = lows.begin() + static_cast<std::ptrdiff_t>(lows.size() / 10);
  std::nth_element(lows.begin(), tenth, lows.end());
  const double floor = *tenth;
  // The target's lowest point (joints and tips) relative to its root, for a pose.
  const Vector3d target_root_rest = target_.links[0].joint_rest_m;
  auto target_low = [&](const std::vector<Quaterniond>& global) {
    core::Pose pose;
    pose.root_position_m = target_root_rest;
    pose.local_rotations = core::local_from_global(target_, global);
    const std::vector<Eigen::Isometry3d> t = core::forward_kinematics(target_, pose);
    double low = std::numeric_limits<double>::infinity();
    for (int l = 0; l < nl; ++l)
      low = std::min({low, (t[l] * target_.links[l].joint_rest_m).y(),
                      (t[l] * target_.links[l].tip_rest_m).y()});
    return low - target_root_rest.y();
  };
  const double target_rest_low =
      target_root_rest.y() + target_low(std::vector<Quaterniond>(nl, Quaterniond::Identity()));
  // Heights above the floor scale with the root's rest height above the lowest rest point.
  const double rest_root_height = position(root_joint).y() - bvh_low_of(rest);
  const double target_root_height = target_root_rest.y() - target_rest_low;
  const double scale = rest_root_height > eps && target_root_height > 0
                           ? target_root_height / rest_root_height
                           : metres;
  std::vector<Quaterniond> global(nl);
  for (int f = 0; f < nf; ++f) {
    Vector3d d = (bvh_root[f] - bvh_root[first_frame_]) * metres;
    d.y() = 0;
    d = facing_ * d;
    const Quaterniond* q = frame_globals_.data() + static_cast<size_t>(f) * nl;
    global.assign(q, q + nl);
    // The target's lowest point is as high above its floor (its rest lowest point) as the BVH
    // skeleton's is above the BVH floor, scaled: feet on the floor stay on the floor.
    const double y = target_rest_low + (bvh_low[f] - floor) * scale - target_low(global);
    frame_root_[f] = Vector3d(d.x() + options_.start_xz_m.x(), y, d.z() + options_.start_xz_m.y());
  }
  if (options_.centre_path && nf > first_frame_) {
    Vector3d lo = frame_root_[first_frame_], hi = lo;
    for (int f = first_frame_; f < nf; ++f) {
      lo = lo.cwiseMin(frame_root_[f]);
      hi = hi.cwiseMax(frame_root_[f]);
    }
    Vector3d centre = 0.5 * (lo + hi);
    centre.y() = 0;
    const Vector3d target(options_.start_xz_m.x(), 0, options_.start_xz_m.y());
    // A walk longer than the capture area is shortened about its middle, so that the
    // performer stays inside the workspace instead of walking into a camera.
    const double extent = std::max(hi.x() - lo.x(), hi.z() - lo.z());
    path_scale_ =
        options_.max_path_m > 0 && extent > options_.max_path_m ? options_.max_path_m / extent : 1;
    for (Vector3d& r : frame_root_) {
      const Vector3d d = r - centre;
      r = Vector3d(target.x() + d.x() * path_scale_, r.y(), target.z() + d.z() * path_scale_);
    }
  }
}

core::Pose BvhMotion::pose_at(double t_s) const {
  const int nl = target_.size();
  const int last = clip_.frame_count - 1;
  double u = first_frame_ + (std::isnan(t_s) ? 0.0 : t_s / clip_.frame_time_s);
  u = std::clamp(u, static_cast<double>(first_frame_), static_cast<double>(last));
  const int i0 = std::min(static_cast<int>(std::floor(u)), last);
  const int i1 = std::min(i0 + 1, last);
  const double w = u - i0;
  std::vector<Quaterniond> global(nl);
  const Quaterniond* a = frame_globals_.data() + static_cast<size_t>(i0) * nl;
  const Quaterniond* b = frame_globals_.data() + static_cast<size_t>(i1) * nl;
  for (int l = 0; l < nl; ++l)
    global[l] = w == 0 ? a[l] : a[l].slerp(w, b[l]).normalized();
  core::Pose pose;
  pose.local_rotations = core::local_from_global(target_, global);
  pose.root_position_m = (1 - w) * frame_root_[i0] + w * frame_root_[i1];
  return pose;
}

std::optional<double> BvhMotion::duration_s() const {
  return (clip_.frame_count - 1 - first_frame_) * clip_.frame_time_s;
}

}  // namespace ti::studio
