// SPDX-License-Identifier: MIT
// A downstream user's program: includes the umbrella header and runs one
// phase update, returning non-zero if the version macro is missing.
#include <hurdle/hurdle.hpp>

int main() {
  static_assert(HURDLE_VERSION_MAJOR == 0, "consumer built against an unexpected hurdle");
  return hurdle::version_string()[0] == '\0' ? 1 : 0;
}
