// The exception wall: module and thread boundaries call their bodies through
// CatchAll, so nothing thrown inside (c10::Error from a TORCH_CHECK,
// cv::Exception, std::bad_alloc, std::out_of_range) crosses them. Anything
// thrown becomes a Status: RESOURCE_EXHAUSTED for allocation failures,
// INTERNAL otherwise, with the exception's message.
#pragma once

#include <c10/util/Exception.h>

#include <exception>
#include <new>
#include <string>
#include <type_traits>
#include <utility>

#include "core/engine/status.h"

namespace mg {

// True for the messages allocators throw with when memory runs out
// (LibTorch's CPU and CUDA allocators, OpenCV's).
inline bool IsAllocationFailure(const std::string& message) {
  for (const char* marker :
       {"can't allocate memory", "out of memory", "Out of memory",
        "Insufficient memory", "bad_alloc", "failed to allocate"}) {
    if (message.find(marker) != std::string::npos) return true;
  }
  return false;
}

// The Status for an exception caught in `where`.
inline Status StatusFromException(const std::string& where,
                                  std::exception_ptr caught) {
  std::string message;
  bool allocation = false;
  try {
    std::rethrow_exception(caught);
  } catch (const std::bad_alloc& e) {
    message = std::string("out of memory (") + e.what() + ")";
    allocation = true;
  } catch (const c10::OutOfMemoryError& e) {
    message = std::string("the device ran out of memory: ") +
              e.what_without_backtrace();
    allocation = true;
  } catch (const c10::Error& e) {
    message = e.what_without_backtrace();  // the backtrace is pages long
  } catch (const std::exception& e) {
    message = e.what();
  } catch (...) {
    message = "unknown exception";
  }
  allocation = allocation || IsAllocationFailure(message);
  return Status(
      allocation ? StatusCode::kResourceExhausted : StatusCode::kInternal,
      where + ": " + message);
}

// Runs `body` (returning Status or StatusOr<T>); what it throws comes back
// as StatusFromException(where, ...).
template <typename Body>
auto CatchAll(const std::string& where, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (...) {
    return StatusFromException(where, std::current_exception());
  }
}

}  // namespace mg
