#pragma once
// The check every hostile-input test makes: `call()` throws wts::InputError with a one-line message that
// names the file and the field.
#include <gtest/gtest.h>

#include <string>

#include "core/error.h"

namespace wts_test {

template <class Call>
void ExpectInputErrorNaming(Call call, const std::string& file, const std::string& field) {
  try {
    call();
    ADD_FAILURE() << "expected InputError naming " << field;
  } catch (const wts::InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(file), std::string::npos) << msg;
    EXPECT_NE(msg.find(field), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

}  // namespace wts_test
