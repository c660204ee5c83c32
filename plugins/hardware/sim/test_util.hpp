#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "pretouch/core/error.hpp"

namespace pretouch::sim::test {

/// A fresh directory under the system temp dir, removed at destruction.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    std::random_device rd;
    path = std::filesystem::temp_directory_path() /
           ("pretouch_sim_" + std::to_string(rd()) + std::to_string(rd()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = path / name;
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p) << text;
    return p.string();
  }
};

inline std::string sourceConfig(const std::string& rel) {
  return std::string(PRETOUCH_SOURCE_DIR) + "/configs/" + rel;
}

/// The message of the pretouch::Error `f` throws ("" and a test failure if it does not).
template <class F>
std::string errorOf(F&& f) {
  try {
    f();
  } catch (const pretouch::Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "threw a non-pretouch exception: " << e.what();
    return e.what();
  }
  ADD_FAILURE() << "did not throw";
  return {};
}

}  // namespace pretouch::sim::test
