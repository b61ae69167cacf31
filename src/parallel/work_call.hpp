#pragma once
// Calling a task's work inside a worker process: what it returns, or the message of what it threw, so that the
// farm's one-shot children and the pool's long-lived workers report a failing task the same way.
#include <exception>
#include <functional>
#include <string>

namespace modloco::detail {

/// `work(input)`; false with the exception's message in `out` when it threw
inline bool call_work(const std::function<std::string(const std::string&)>& work, const std::string& input,
                      std::string& out) {
  try {
    out = work(input);
    return true;
  } catch (const std::exception& e) {
    out = e.what();
  } catch (...) {
    out = "unknown exception";
  }
  return false;
}

}  // namespace modloco::detail
