// The text of a YAML or JSON document, made safe for cv::FileStorage before it reads it: the rig
// file, the skeleton and pose files and MakeHuman's JSON.
//
// OpenCV's parsers recurse once per level of nesting, so a file nested some 70,000 levels deep
// (140 kB of `[` or of YAML's `- - -`) overflows the stack; and they read integers into 32 bits,
// so 4294967297 reads as 1. check_nesting() refuses a document nested deeper than kMaxNesting
// levels, counting what OpenCV nests on: `[` and `{` outside strings and comments, and in YAML's
// block style each `- ` and `key:`, also several on one line (`a: b: c: 1`). prepare_document()
// does that check and hands every integer beyond 32 bits on as a real of the same value, which the
// field reader refuses in an integer field ("4294967297 is out of range [0, 1048576]") and reads
// exactly in a number field.
//
// Thread-safety: free functions without shared state.
#pragma once

#include <opencv2/core/persistence.hpp>
#include <string>
#include <string_view>

namespace ti::io {

// How deep a document may nest. A rig file is 6 levels deep (its map, clusters, a cluster, its
// cameras, a camera, its rotation), a skeleton file 4: the limit is far above any real file and
// far below what overflows a thread's stack.
inline constexpr int kMaxNesting = 64;

enum class Syntax { kJson, kYaml };

// How many levels deep OpenCV's reader nests when it reads `text`: {"a": [1]} is 2 deep. Throws
// core::Error "<name>: line <n>: <what>" for what OpenCV reads otherwise than it seems, or
// otherwise in its versions: in JSON a backslash in a key (where versions end the key or not);
// in YAML a \x or octal escape in a quoted string (read in the wrong base, and the character
// after it dropped, a closing quote too), a type tag (`!!str 12`: versions differ), and text
// after the end of the document (at "...", or left of its first column), which OpenCV reads as a
// second document and can loop on for ever.
int nesting_depth(std::string_view text, std::string_view name, Syntax syntax);

// Throws as nesting_depth() does, and core::Error "<name>: line <n>: nested <depth> levels deep
// (the limit is 64)" for a document deeper than kMaxNesting.
void check_nesting(std::string_view text, std::string_view name, Syntax syntax);

// `text` checked as check_nesting() does, with its integers beyond 32 bits written as reals.
std::string prepare_document(std::string_view text, std::string_view name, Syntax syntax);

// `text`, prepared (prepare_document(); YAML gets the `%YAML:1.0` directive OpenCV needs when it
// lacks one), open for reading. Throws as prepare_document() does, and core::Error "<name>:
// <refusal>: <why>" (e.g. "a.json: not valid JSON: ...") for what OpenCV's parser refuses, also
// when the parser lets a standard library exception through (std::length_error for some
// malformed keys), which would otherwise leave every reader's contract of core::Error only.
cv::FileStorage open_document(std::string_view text, std::string_view name, Syntax syntax,
                              std::string_view refusal);

}  // namespace ti::io
