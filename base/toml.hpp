// The one way HIPS includes toml++. toml++ 3.3.0 (Debian 12) states its parser's invariants
// with TOML_ASSERT_ASSUME: an assert() abort in a Debug build and, under NDEBUG, an optimiser
// assumption (undefined behaviour when it does not hold). Fuzzing keeps finding inputs that
// break them ("[[[1]]]", "a=[}]", ...; fixed upstream after 3.3.0). Here every such check throws
// TomlCheckFailed in every build, so a malformed file is an error the caller reports, never
// an abort or undefined behaviour. Every translation unit must include toml++ through this
// header (the library is header-only: one configuration everywhere keeps the ODR).
#pragma once

#include <stdexcept>

namespace hips::base {
/// A toml++ internal check failed on malformed input.
struct TomlCheckFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};
[[noreturn]] inline void toml_check_failed(const char* expr) { throw TomlCheckFailed(expr); }
}  // namespace hips::base

#ifdef NDEBUG
#define HIPS_TOML_RESTORE_NDEBUG
#undef NDEBUG  // toml++ replaces TOML_ASSERT by nothing under NDEBUG
#endif
#undef TOML_ASSERT
#define TOML_ASSERT(expr) ((expr) ? static_cast<void>(0) : ::hips::base::toml_check_failed(#expr))
#include <toml++/toml.h>
#ifdef HIPS_TOML_RESTORE_NDEBUG
#define NDEBUG
#undef HIPS_TOML_RESTORE_NDEBUG
#include <cassert>  // re-read: assert() follows NDEBUG again
#endif
