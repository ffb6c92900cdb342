// Checks the one-line InputError of the glc JSON contracts (classify, project).
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/error.h"

namespace rayspace::glc::testing {

// Runs `run` on the parsed `text` (source name "in.json") and expects one
// InputError line starting "in.json: " that contains every needle.
inline void ExpectJsonInputError(const std::function<void(const nlohmann::json&)>& run,
                                 const std::string& text, const std::vector<std::string>& needles) {
  std::string message;
  try {
    run(nlohmann::json::parse(text));
  } catch (const InputError& error) {
    message = error.what();
  }
  ASSERT_FALSE(message.empty()) << "no error for " << text;
  EXPECT_EQ(message.find('\n'), std::string::npos);
  EXPECT_EQ(message.rfind("in.json: ", 0), 0u) << message;
  for (const std::string& needle : needles) {
    EXPECT_NE(message.find(needle), std::string::npos) << "'" << needle << "' not in: " << message;
  }
}

}  // namespace rayspace::glc::testing
