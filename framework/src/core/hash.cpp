#include "pretouch/core/hash.hpp"

#include <cstdio>

namespace pretouch {

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t h) {
  const auto* c = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    h ^= c[i];
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::uint64_t fnv1a64(const std::string& bytes, std::uint64_t h) {
  return fnv1a64(bytes.data(), bytes.size(), h);
}

std::string hashText(std::uint64_t h) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace pretouch
