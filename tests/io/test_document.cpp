// The text of a document before cv::FileStorage reads it (io/document.h): its nesting counted as
// OpenCV's readers nest, and its integers beyond 32 bits handed on as reals.
#include <gtest/gtest.h>

#include <climits>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/document.h"
#include "io/field_reader.h"

namespace {

using ti::io::Syntax;

std::string repeat(const std::string& s, int n) {
  std::string out;
  for (int i = 0; i < n; ++i)
    out += s;
  return out;
}

std::string error_of(const std::string& text, Syntax syntax) {
  try {
    ti::io::check_nesting(text, "doc", syntax);
  } catch (const ti::core::Error& e) {
    return e.what();
  }
  return "(accepted)";
}

// How deep the tree is that OpenCV builds from `text`.
int opencv_depth(const cv::FileNode& n) {
  if (!n.isSeq() && !n.isMap())
    return 0;
  int depth = 0;
  for (const cv::FileNode& child : n)
    depth = std::max(depth, opencv_depth(child));
  return depth + 1;
}

int opencv_depth(const std::string& text, Syntax syntax) {
  const int format = syntax == Syntax::kJson ? cv::FileStorage::FORMAT_JSON : 0;
  cv::FileStorage fs(syntax == Syntax::kJson ? text : "%YAML:1.0\n" + text,
                     cv::FileStorage::READ | cv::FileStorage::MEMORY | format);
  return opencv_depth(fs.root());
}

TEST(Document, DepthIsWhatOpenCvNests) {
  const std::vector<std::string> json = {
      R"({"a": 1})",
      R"({"a": [1, [2, {"b": []}]]})",
      R"({"a": "[[[{{{", "b": "]]]\"", "c": [["\"]]]"]]})",
      "{\"a\": 1, // [[[[\n \"b\": /* {{{{ */ [2]}",
      R"({"a": "x\\", "b": [[["\\"]]]})",
  };
  for (const std::string& text : json)
    EXPECT_EQ(ti::io::nesting_depth(text, "doc", Syntax::kJson), opencv_depth(text, Syntax::kJson))
        << text;
  const std::vector<std::string> yaml = {
      "a: 1\n",
      "a: [1, [2, {b: []}]]\n",
      "a:\n  - 1\n  -\n    b: 2\n    c:\n      - [3]\n",
      "a: - - - 1\n",
      "a: b: c: 1\n",
      "a:b:c:d\n",
      "a: '[[[{{' # [[[[\nb: \"]]]\"\n# {{{{\nc: [[\"[\", ']']]\n",
      "a: x[y] # z [\nb: {k[: [1], m: [[2]]}\n",
      "a: [ab#c, [x]]\nb: 'it''s [x'\n",
      "a: [1,\n    [2,\n     3]]\nb:\n  - {c: 1,\n     d: [4]}\n",
      "%YAML:1.0\n---\na: - [1]\n",
  };
  for (const std::string& text : yaml)
    EXPECT_EQ(ti::io::nesting_depth(text, "doc", Syntax::kYaml), opencv_depth(text, Syntax::kYaml))
        << text;
}

TEST(Document, DeepNestingIsRefusedNamingTheFileAndTheDepth) {
  EXPECT_EQ(error_of(R"({"a": )" + repeat("[", 70000) + repeat("]", 70000) + "}", Syntax::kJson),
            "doc: line 1: nested 70001 levels deep (the limit is 64)");
  for (const char* open : {"[", "{a: ", "- ", "a: ", "a:", "-"})
    EXPECT_EQ(error_of("a: " + repeat(open, 70000) + "x\n", Syntax::kYaml),
              "doc: line 1: nested 70001 levels deep (the limit is 64)")
        << open;
  EXPECT_EQ(error_of("a: 1\nb:\n  " + repeat("[", 65), Syntax::kYaml),
            "doc: line 3: nested 66 levels deep (the limit is 64)");
  // 64 levels are read.
  EXPECT_EQ(error_of(R"({"a": )" + repeat("[", 63) + repeat("]", 63) + "}", Syntax::kJson),
            "(accepted)");
  EXPECT_EQ(error_of("a: " + repeat("- ", 63) + "1\n", Syntax::kYaml), "(accepted)");
}

TEST(Document, BracketsInStringsAndCommentsDoNotCount) {
  const std::string brackets = repeat("[{", 100);
  EXPECT_EQ(ti::io::nesting_depth(R"({"a": ")" + brackets + R"(", "b": 1} // )" + brackets, "doc",
                                  Syntax::kJson),
            1);
  EXPECT_EQ(ti::io::nesting_depth("a: '" + brackets + "'\nb: \"" + brackets + "\" # " + brackets +
                                      "\n# " + brackets + "\nc: x" + brackets + "\n",
                                  "doc", Syntax::kYaml),
            1);
}

TEST(Document, WhatOpenCvReadsOtherwiseThanItSeemsIsRefused) {
  // OpenCV ends this string at the third quote, so the brackets after it nest.
  EXPECT_EQ(error_of("a: [\"\\1\", \", [[[[]]]]]\n", Syntax::kYaml),
            "doc: line 1: a \\x or octal escape in a quoted string");
  EXPECT_EQ(error_of(R"({"a\": [[1]]})", Syntax::kJson), "doc: line 1: a backslash in a key");
  EXPECT_EQ(error_of("a: !!str 12\n", Syntax::kYaml), "doc: line 1: a type tag (!...)");
  // After the end of the document OpenCV reads on, and loops for ever on a line that starts
  // with '-'.
  EXPECT_EQ(error_of("a: 1\n...\n-\n", Syntax::kYaml),
            "doc: line 3: text after the end of the document");
  EXPECT_EQ(error_of("  a: 1\nb: 2\n", Syntax::kYaml),
            "doc: line 2: text after the end of the document");
  EXPECT_EQ(error_of("a: 1\n...\n# a comment\n\n", Syntax::kYaml), "(accepted)");
}

TEST(Document, IntegersBeyond32BitsBecomeReals) {
  EXPECT_EQ(ti::io::prepare_document(
                R"({"a": 4294967297, "b": "4294967297", "c": [2147483647, 2147483648, -2147483648,)"
                R"( -2147483649, 1.5, 1e10, 0x100000000, 99999999999999999999]})",
                "doc", Syntax::kJson),
            R"({"a": 4294967297.0, "b": "4294967297", "c": [2147483647, 2147483648.0, -2147483648,)"
            R"( -2147483649.0, 1.5, 1e10, 4294967296.0, 1e+20]})");
  EXPECT_EQ(ti::io::prepare_document("a: 4294967297 # 4294967297\nb: '4294967297'\nc: x4294967297\n"
                                     "d:\n  - 4294967297\n  - [1, 4294967297]\n",
                                     "doc", Syntax::kYaml),
            "a: 4294967297.0 # 4294967297\nb: '4294967297'\nc: x4294967297\n"
            "d:\n  - 4294967297.0\n  - [1, 4294967297.0]\n");
  // A sign stays as it was, so that the structure does too: "--+4294967297" is two sequences
  // and a number, and "--4294967297.0" would be one sequence and a negative number.
  const std::string signs = "--+4294967297\n";
  const std::string prepared = ti::io::prepare_document(signs, "doc", Syntax::kYaml);
  EXPECT_EQ(prepared, "--+4294967297.0\n");
  EXPECT_EQ(ti::io::nesting_depth(prepared, "doc", Syntax::kYaml),
            ti::io::nesting_depth(signs, "doc", Syntax::kYaml));
  EXPECT_EQ(ti::io::prepare_document("[+4294967297, -4294967297]", "doc", Syntax::kJson),
            "[+4294967297.0, -4294967297.0]");
}

// What FieldReader::integer makes of `value`, for a field of any int.
std::string int_field(const std::string& value, Syntax syntax) {
  const std::string text = syntax == Syntax::kJson ? R"({"v": )" + value + "}" : "v: " + value;
  try {
    const std::string prepared = ti::io::prepare_document(text, "f", syntax);
    cv::FileStorage fs(syntax == Syntax::kJson ? prepared : "%YAML:1.0\n" + prepared,
                       cv::FileStorage::READ | cv::FileStorage::MEMORY |
                           (syntax == Syntax::kJson ? cv::FileStorage::FORMAT_JSON : 0));
    return std::to_string(ti::io::FieldReader("f").integer(fs.root(), "v", "v", INT_MIN, INT_MAX));
  } catch (const ti::core::Error& e) {
    return e.what();
  }
}

TEST(Document, AnIntFieldTakesExactlyTheInts) {
  for (Syntax syntax : {Syntax::kJson, Syntax::kYaml}) {
    EXPECT_EQ(int_field("2147483647", syntax), "2147483647");
    EXPECT_EQ(int_field("-2147483648", syntax), "-2147483648");
    EXPECT_EQ(int_field("2147483648", syntax),
              "f: v: 2147483648 is out of range [-2147483648, 2147483647]");
    EXPECT_EQ(int_field("-2147483649", syntax),
              "f: v: -2147483649 is out of range [-2147483648, 2147483647]");
    EXPECT_EQ(int_field("4294967297", syntax),
              "f: v: 4294967297 is out of range [-2147483648, 2147483647]");
    EXPECT_EQ(int_field("1e10", syntax), "f: v: 1e+10 is out of range [-2147483648, 2147483647]");
    EXPECT_EQ(int_field("1.5", syntax), "f: v: expected an integer, found a number (1.5)");
    EXPECT_EQ(int_field("2.0", syntax), "f: v: expected an integer, found a number (2)");
  }
}

}  // namespace
