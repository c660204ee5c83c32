#pragma once
// A stable 64-bit FNV-1a hash: the experiment's ids and config hashes, the sim's cache keys.

#include <cstddef>
#include <cstdint>
#include <string>

#include "pretouch/core/export.hpp"

namespace pretouch {

constexpr std::uint64_t kFnv1a64Basis = 0xcbf29ce484222325ULL;

/// FNV-1a over `size` bytes at `data`, continuing from `h` (the basis to start).
PRETOUCH_API std::uint64_t fnv1a64(const void* data, std::size_t size,
                                   std::uint64_t h = kFnv1a64Basis);
/// The same over a string's bytes.
PRETOUCH_API std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t h = kFnv1a64Basis);
/// 16 lower-case hex digits.
PRETOUCH_API std::string hashText(std::uint64_t h);

}  // namespace pretouch
