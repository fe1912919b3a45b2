#include "bvh.h"

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <limits>
#include <numbers>
#include <unordered_map>

#include "core/error.h"
#include "file.h"

namespace ti::io {

bool is_bvh_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

char ascii_lower(char c) {
  return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c;
}

namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

// ---------------------------------------------------------------------------------------------
// Text helpers

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\v' || c == '\f';
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size())
    return false;
  for (size_t i = 0; i < a.size(); ++i)
    if (ascii_lower(a[i]) != ascii_lower(b[i]))
      return false;
  return true;
}

bool istarts_with(std::string_view s, std::string_view prefix) {
  return s.size() >= prefix.size() && iequals(s.substr(0, prefix.size()), prefix);
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_bvh_space(s.front()))
    s.remove_prefix(1);
  while (!s.empty() && is_bvh_space(s.back()))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && is_bvh_space(s[i]))
      ++i;
    const size_t b = i;
    while (i < s.size() && !is_bvh_space(s[i]))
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
    while (pos_ < text_.size() && is_bvh_space(text_[pos_])) {
      if (at_eol()) {
        consume_eol();
      } else {
        ++pos_;
      }
    }
    Token t;
    t.line = line_;
    const size_t b = pos_;
    while (pos_ < text_.size() && !is_bvh_space(text_[pos_]))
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
      if (!is_bvh_space(text_[i]))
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
    throw core::Error(std::string(name_) + ":" + std::to_string(line) + ": " + message);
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

// The rotation by `degrees` about axis 0, 1 or 2 (x, y, z).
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

}  // namespace

void check_clip(const BvhClip& clip) {
  const std::string what = "BVH clip " + quote(clip.name) + ": ";
  if (clip.joints.empty())
    throw core::Error(what + "no joints");
  if (clip.channel_count < 0 || clip.frame_count < 0)
    throw core::Error(what + "negative channel or frame count");
  for (size_t i = 0; i < clip.joints.size(); ++i) {
    const BvhJoint& j = clip.joints[i];
    const int parent = j.parent;
    if (i == 0 ? parent != -1 : (parent < 0 || parent >= static_cast<int>(i)))
      throw core::Error(what + "joint " + quote(j.name) + " has parent " + std::to_string(parent) +
                        " (parents must precede children, the root being first)");
    if (j.first_channel < 0 ||
        j.first_channel + static_cast<long long>(j.channels.size()) > clip.channel_count)
      throw core::Error(what + "the channels of joint " + quote(j.name) + " are out of range");
  }
  if (clip.values.size() !=
      static_cast<size_t>(clip.frame_count) * static_cast<size_t>(clip.channel_count))
    throw core::Error(what + std::to_string(clip.values.size()) + " values for " +
                      std::to_string(clip.frame_count) + " frames of " +
                      std::to_string(clip.channel_count) + " channels");
}

std::vector<Eigen::Isometry3d> bvh_transforms(const BvhClip& clip, const double* values) {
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

std::pair<double, double> rest_height_and_lowest(const BvhClip& clip) {
  const std::vector<Eigen::Isometry3d> rest = bvh_transforms(clip, nullptr);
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
    throw core::Error("BVH clip " + quote(name) + ": frame " + std::to_string(frame) +
                      " out of range [0, " + std::to_string(frame_count) + ")");
  return bvh_transforms(*this, values.data() + static_cast<size_t>(frame) * channel_count);
}

std::vector<Eigen::Isometry3d> BvhClip::rest_transforms() const {
  check_clip(*this);
  return bvh_transforms(*this, nullptr);
}

BvhClip parse_bvh(std::string_view text, std::string_view name) {
  return Parser(text, name).parse();
}

BvhClip load_bvh(const std::filesystem::path& path) {
  return parse_bvh(read_file(path, "BVH file"), path.string());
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
  throw core::Error("metres_per_unit: BvhUnit::kAuto has no size (call detect_unit first)");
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
  throw core::Error("BVH clip " + quote(clip.name) + ": the rest pose is " +
                    std::to_string(height) +
                    " file units tall, which is not an adult's height (1.2 to 2.2 m) in m, cm, mm, "
                    "inch, cmu or foot; set the unit (BvhOptions::unit)");
}

}  // namespace ti::io
