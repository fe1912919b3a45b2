#include "document.h"

#include <opencv2/core.hpp>

#include <algorithm>
#include <charconv>
#include <climits>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace ti::io {

namespace {

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

bool is_alnum(char c) {
  return is_digit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}

int digit_value(char c) {
  if (is_digit(c))
    return c - '0';
  if (c >= 'a' && c <= 'f')
    return c - 'a' + 10;
  if (c >= 'A' && c <= 'F')
    return c - 'A' + 10;
  return 99;
}

// An integer literal that does not fit 32 bits: text[begin, end) and its value.
struct WideInteger {
  std::size_t begin, end;
  double value;
};

// What a scan found: the deepest nesting, the line where it is first reached, and the integers
// beyond 32 bits.
struct Scan {
  int depth = 0;
  int line = 0;
  std::vector<WideInteger> wide;
};

[[noreturn]] void refuse(std::string_view name, int line, const std::string& what) {
  throw core::Error(std::string(name) + ": line " + std::to_string(line) + ": " + what);
}

// Reads the number at text[p] as OpenCV does and returns where it ends: a real when its digits
// run into '.', 'e' or 'E', else an integer in C's notation (42, 0x2a, 052), as strtoll reads it.
// Integers beyond 32 bits go to scan.wide.
std::size_t read_number(std::string_view text, std::size_t p, Scan& scan) {
  std::size_t q = p;
  if (q < text.size() && (text[q] == '+' || text[q] == '-'))
    ++q;
  const std::size_t digits = q;
  while (q < text.size() && is_digit(text[q]))
    ++q;
  if (q < text.size() && (text[q] == '.' || text[q] == 'e' || text[q] == 'E')) {
    while (q < text.size() &&
           (is_alnum(text[q]) || text[q] == '.' || text[q] == '+' || text[q] == '-'))
      ++q;
    return q;
  }
  q = digits;
  int base = 10;
  if (q + 2 < text.size() && text[q] == '0' && (text[q + 1] == 'x' || text[q + 1] == 'X') &&
      digit_value(text[q + 2]) < 16) {
    base = 16;
    q += 2;
  } else if (q < text.size() && text[q] == '0') {
    base = 8;
  }
  const std::size_t first = q;
  long double value = 0;
  while (q < text.size() && digit_value(text[q]) < base)
    value = value * base + digit_value(text[q++]);
  if (q == first)
    return std::max(q, p + 1);  // not a number: OpenCV refuses it
  if (text[p] == '-')
    value = -value;
  if (value < INT_MIN || value > INT_MAX)
    scan.wide.push_back({p, q, static_cast<double>(value)});
  return q;
}

// Follows OpenCV's JSON reader: strings with backslash escapes, // and /* */ comments, and a
// level for each [ and {.
class JsonScanner {
 public:
  JsonScanner(std::string_view text, std::string_view name, Scan& scan)
      : text_(text), name_(name), scan_(scan) {}

  void run() {
    for (std::size_t p = 0; p < text_.size(); ++p) {
      const char c = text_[p];
      const char next = p + 1 < text_.size() ? text_[p + 1] : '\0';
      if (c == '\n') {
        ++line_;
      } else if (c == '"') {
        p = string_end(p);
        expect_key_ = false;
      } else if (c == '/' && next == '/') {
        p = std::min(text_.find('\n', p), text_.size()) - 1;
      } else if (c == '/' && next == '*') {
        for (p += 2; p + 1 < text_.size() && !(text_[p] == '*' && text_[p + 1] == '/'); ++p)
          line_ += text_[p] == '\n';
        ++p;
      } else if (c == '[' || c == '{') {
        open_.push_back(c);
        expect_key_ = c == '{';
        if (static_cast<int>(open_.size()) > scan_.depth) {
          scan_.depth = static_cast<int>(open_.size());
          scan_.line = line_;
        }
      } else if (c == ']' || c == '}') {
        if (!open_.empty())
          open_.pop_back();
        expect_key_ = false;
      } else if (c == ',') {
        expect_key_ = !open_.empty() && open_.back() == '{';
      } else if (is_digit(c) || c == '-' || c == '+' || c == '.') {
        p = read_number(text_, p, scan_) - 1;
        expect_key_ = false;
      }
    }
  }

 private:
  // The closing quote of the string opening at text[p], or the end of its line (where OpenCV
  // refuses the file). A backslash escapes the next character in a value; OpenCV's versions
  // differ on whether it does in a key, so a key with one is refused.
  std::size_t string_end(std::size_t p) {
    const bool key = expect_key_;
    for (++p; p < text_.size() && text_[p] != '"' && text_[p] != '\n'; ++p) {
      if (text_[p] != '\\')
        continue;
      if (key)
        refuse(name_, line_, "a backslash in a key");
      if (p + 1 < text_.size() && text_[p + 1] != '\n')
        ++p;
    }
    if (p < text_.size() && text_[p] == '\n')
      --p;  // the line is counted where the scan goes on
    return p;
  }

  std::string_view text_;
  std::string_view name_;
  Scan& scan_;
  std::vector<char> open_;
  bool expect_key_ = false;
  int line_ = 1;
};

// Follows OpenCV's YAML reader, which nests on a flow collection ([ and { where a value starts)
// and on a block collection: a sequence at each `-` that starts a value, a map at each key, which
// is whatever stands before a `:` (`a: b: 1` is a map in a map). Keys, unquoted strings, quoted
// strings (one line each) and comments are read as it reads them, so that brackets and colons in
// them count only where they nest.
class YamlScanner {
 public:
  YamlScanner(std::string_view text, std::string_view name, Scan& scan)
      : text_(text), name_(name), scan_(scan) {}

  void run() {
    std::size_t start = 0;
    for (;;) {
      std::size_t end = std::min(text_.find('\n', start), text_.size());
      line_start_ = start;
      line_end_ = end > start && text_[end - 1] == '\r' ? end - 1 : end;
      ++line_;
      if (flows_.empty())
        block_line();
      else
        flow(start);
      if (end == text_.size())
        break;
      start = end + 1;
    }
  }

 private:
  struct Block {
    std::size_t column;
    bool map;
  };
  // Where a flow collection is: before an element (after its opening bracket or an element), after
  // the comma before an element, in a key of a map, or before the key's value.
  enum class Flow { kElement, kComma, kKey, kValue };

  char at(std::size_t p) const { return p < line_end_ ? text_[p] : '\0'; }

  // The first `c` at or after text[p] on the line, or the line's end.
  std::size_t find_in_line(std::size_t p, char c) const {
    return std::min(text_.substr(0, line_end_).find(c, p), line_end_);
  }

  std::size_t skip_spaces(std::size_t p) const {
    while (p < line_end_ && (text_[p] == ' ' || text_[p] == '\t'))
      ++p;
    return p;
  }

  void note_depth() {
    const int depth = static_cast<int>(blocks_.size() + flows_.size());
    if (depth > scan_.depth) {
      scan_.depth = depth;
      scan_.line = line_;
    }
  }

  // OpenCV reads a number where a value starts with a digit, a sign before a digit or '.', or a
  // '.' before a letter or digit.
  bool number_starts(std::size_t p) const {
    const char c = at(p), d = at(p + 1);
    return is_digit(c) || ((c == '-' || c == '+') && (is_digit(d) || d == '.')) ||
           (c == '.' && is_alnum(d));
  }

  // Past the quoted string opening at text[p] ('it''s', "a\"b"). OpenCV reads \x and octal
  // escapes in the wrong base and then skips the character after them, a closing quote too, so
  // where such a string ends is not what it seems: they are refused.
  std::size_t skip_quoted(std::size_t p) const {
    const char quote = text_[p];
    for (++p; p < line_end_; ++p) {
      if (text_[p] == quote) {
        if (quote == '\'' && at(p + 1) == '\'') {
          ++p;
          continue;
        }
        return p + 1;
      }
      if (quote == '"' && text_[p] == '\\') {
        const char e = at(p + 1);
        if (e == 'x' || (e >= '0' && e <= '7'))
          refuse(name_, line_, "a \\x or octal escape in a quoted string");
        ++p;
      }
    }
    return line_end_;
  }

  // Where the document has ended (at "...", left of its first column or after a flow collection
  // that is all of it), OpenCV reads on as if a second one followed, and a line there that starts
  // with '-' (not "---") sends it into an endless loop.
  [[noreturn]] void refuse_after_end() const {
    refuse(name_, line_, "text after the end of the document");
  }

  // OpenCV's versions read a value after a type tag (!!str 12, !!binary) differently, and the
  // files read here have none.
  [[noreturn]] void refuse_tag() const { refuse(name_, line_, "a type tag (!...)"); }

  // A block collection whose first key or `-` is at `column`: a new one unless it is the open one.
  void open_block(std::size_t column, bool map) {
    if (blocks_.empty() || blocks_.back().column < column) {
      blocks_.push_back({column, map});
      note_depth();
    }
  }

  void block_line() {
    const std::size_t p = skip_spaces(line_start_);
    if (p == line_end_ || text_[p] == '#')
      return;
    const std::size_t column = p - line_start_;
    const std::string_view rest = text_.substr(p, line_end_ - p);
    if (ended_)
      refuse_after_end();
    if (column == 0 && rest.starts_with("...")) {
      ended_ = true;
      blocks_.clear();
      return;
    }
    if (column == 0 && blocks_.empty() && rest.starts_with("---")) {
      value(p + 3);  // the start of one
      return;
    }
    if (column == 0 && blocks_.empty() && rest.starts_with("%"))
      return;  // a directive
    const bool open = !blocks_.empty();
    while (!blocks_.empty() && blocks_.back().column > column)
      blocks_.pop_back();
    if (open && blocks_.empty())
      refuse_after_end();  // left of the document's first column
    if (!blocks_.empty() && blocks_.back().column == column && blocks_.back().map) {
      // The next key of an open map: OpenCV takes all before the ':' as the key.
      const std::size_t colon = find_in_line(p, ':');
      if (text_[p] != '-' && colon < line_end_)
        value(colon + 1);
      return;
    }
    value(p);
  }

  // A value in block style that starts at or after text[p].
  void value(std::size_t p) {
    for (;;) {
      p = skip_spaces(p);
      const char c = at(p);
      if (p == line_end_ || c == '#')
        return;  // the value is on a later line
      const std::size_t column = p - line_start_;
      if (c == '!') {
        refuse_tag();
      } else if (number_starts(p)) {
        read_number(text_, p, scan_);
        return;
      } else if (c == '\'' || c == '"') {
        skip_quoted(p);
        return;
      } else if (c == '[' || c == '{') {
        open_flow(c);
        flow(p + 1);
        return;
      } else if (c == '-') {
        open_block(column, false);
        ++p;
      } else {
        const std::size_t colon = find_in_line(p, ':');
        if (colon == line_end_)
          return;  // a string to the end of the line
        open_block(column, true);
        p = colon + 1;
      }
    }
  }

  void open_flow(char bracket) {
    flows_.push_back(bracket);
    state_ = Flow::kElement;
    first_ = true;
    note_depth();
  }

  // Follows the open flow collections from text[p] to the end of the line.
  void flow(std::size_t p) {
    while (p < line_end_) {
      if (state_ == Flow::kKey) {
        while (p < line_end_ && text_[p] != ':')
          ++p;
        if (p == line_end_)
          return;
        ++p;
        state_ = Flow::kValue;
        continue;
      }
      p = skip_spaces(p);
      const char c = at(p);
      if (p == line_end_ || c == '#')
        return;
      if (state_ == Flow::kElement) {
        if (c == ']' || c == '}') {
          flows_.pop_back();
          first_ = false;
          if (flows_.empty()) {
            ended_ = blocks_.empty();
            return;  // what follows on the line is a comment or an error
          }
          ++p;
        } else if (first_ || c == ',') {
          p += c == ',' && !first_;
          state_ = Flow::kComma;
        } else {
          ++p;  // OpenCV refuses a missing comma
        }
      } else if (state_ == Flow::kComma) {
        if (flows_.back() == '{') {
          state_ = Flow::kKey;
        } else if (c == ']') {
          // `[1, ]`: OpenCV ends the sequence and leaves the bracket to the one around it.
          flows_.pop_back();
          state_ = Flow::kElement;
          first_ = false;
          if (flows_.empty()) {
            ended_ = blocks_.empty();
            return;
          }
        } else {
          state_ = Flow::kValue;
        }
      } else {
        p = flow_value(p);
      }
    }
  }

  // The value at text[p] in a flow collection; returns where the scan goes on.
  std::size_t flow_value(std::size_t p) {
    const char c = text_[p];
    if (c == '!')
      refuse_tag();
    if (c == '[' || c == '{') {
      open_flow(c);
      return p + 1;
    }
    state_ = Flow::kElement;
    first_ = false;
    if (number_starts(p))
      return read_number(text_, p, scan_);
    if (c == '\'' || c == '"')
      return skip_quoted(p);
    while (p < line_end_ && text_[p] != ',' && text_[p] != ']' && text_[p] != '}')
      ++p;
    return p;
  }

  std::string_view text_;
  std::string_view name_;
  Scan& scan_;
  std::size_t line_start_ = 0, line_end_ = 0;
  int line_ = 0;
  std::vector<Block> blocks_;
  std::vector<char> flows_;
  Flow state_ = Flow::kElement;
  bool first_ = true;   // no element of the innermost flow collection yet
  bool ended_ = false;  // the document has ended
};

Scan scan_all(std::string_view text, std::string_view name, Syntax syntax) {
  Scan s;
  if (syntax == Syntax::kJson)
    JsonScanner(text, name, s).run();
  else
    YamlScanner(text, name, s).run();
  return s;
}

Scan scan(std::string_view text, std::string_view name, Syntax syntax) {
  Scan s = scan_all(text, name, syntax);
  if (s.depth > kMaxNesting)
    refuse(name, s.line,
           "nested " + std::to_string(s.depth) + " levels deep (the limit is " +
               std::to_string(kMaxNesting) + ")");
  return s;
}

// `value` as a real that OpenCV reads back: "4294967297.0", "1e+20".
std::string real_text(double value) {
  if (!std::isfinite(value))
    return value < 0 ? "-1e999" : "1e999";
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, value);
  std::string s(buf, end);
  if (s.find_first_of(".e") == std::string::npos)
    s += ".0";
  return s;
}

}  // namespace

int nesting_depth(std::string_view text, std::string_view name, Syntax syntax) {
  return scan_all(text, name, syntax).depth;
}

void check_nesting(std::string_view text, std::string_view name, Syntax syntax) {
  scan(text, name, syntax);
}

std::string prepare_document(std::string_view text, std::string_view name, Syntax syntax) {
  const Scan s = scan(text, name, syntax);
  std::string out;
  out.reserve(text.size() + 8 * s.wide.size());
  std::size_t copied = 0;
  for (const WideInteger& w : s.wide) {
    out.append(text, copied, w.begin - copied);
    // A '+' stays: in YAML's "-+4294967297" the '-' opens a sequence, in "-4294967297.0" it
    // would be the number's sign.
    if (text[w.begin] == '+')
      out += '+';
    out += real_text(w.value);
    copied = w.end;
  }
  out.append(text, copied);
  return out;
}

cv::FileStorage open_document(std::string_view text, std::string_view name, Syntax syntax,
                              std::string_view refusal) {
  std::string prepared = prepare_document(text, name, syntax);
  const bool json = syntax == Syntax::kJson;
  if (!json && prepared.rfind("%YAML", 0) != 0)
    prepared.insert(0, "%YAML:1.0\n");
  const std::string what = std::string(name) + ": " + std::string(refusal);
  cv::FileStorage fs;
  try {
    if (!fs.open(prepared,
                 cv::FileStorage::READ | cv::FileStorage::MEMORY |
                     (json ? cv::FileStorage::FORMAT_JSON : cv::FileStorage::FORMAT_YAML)))
      throw core::Error(what);
  } catch (const cv::Exception& e) {
    throw core::Error(what + ": " + e.msg);
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw core::Error(what + " (" + e.what() + ")");
  }
  return fs;
}

}  // namespace ti::io
