#pragma once
// A fresh, empty folder for one test: <system temp>/<prefix>_<test name>_<pid> (the test name and pid keep
// parallel ctest runs apart). The caller removes it in TearDown.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <string>

namespace wts_test {

inline std::filesystem::path FreshTestFolder(const std::string& prefix) {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() /
      (prefix + "_" + (info ? std::string(info->name()) : std::string("suite")) + "_" +
       std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

}  // namespace wts_test
