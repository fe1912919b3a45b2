// The error type thrown by the project's libraries.
//
// Every function in lib/ that can fail on bad input throws ti::core::Error with a message a user
// can act on: it names the file, field or value at fault. GStreamer elements catch it at the vfunc
// boundary and turn it into GST_ELEMENT_ERROR.
#pragma once

#include <stdexcept>
#include <string>

namespace ti::core {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ti::core
