// The message of the core::Error a statement throws, and an expectation on it.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "core/error.h"

namespace ti::test {

// The message of the core::Error that `f` throws ("" when it throws nothing).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace ti::test

// Expects `statement` to throw a core::Error whose message contains `text`.
#define EXPECT_ERROR_HAS(statement, text)                                               \
  do {                                                                                  \
    const std::string message_ = ti::test::error_of([&] { (void)(statement); });        \
    EXPECT_NE(message_.find(text), std::string::npos)                                   \
        << "expected an error containing '" << (text) << "', got '" << message_ << "'"; \
  } while (0)
