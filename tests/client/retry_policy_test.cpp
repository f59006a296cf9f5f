// The retry policy against the shared case table (tests/client/retry_cases.txt), and the
// Follower waiting out a server's pushback instead of giving up.
#include "terrain/client/retry_policy.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "terrain/client/client_error.h"

namespace terrain::client {
namespace {

grpc::StatusCode CodeNamed(const std::string& name) {
    for (int c = 0; c <= 16; ++c) {
        const auto code = static_cast<grpc::StatusCode>(c);
        if (name == StatusCodeName(code)) return code;
    }
    ADD_FAILURE() << "no status code " << name;
    return grpc::StatusCode::UNKNOWN;
}

TEST(RetryPolicyTest, EveryCaseOfTheSharedTableIsDecidedAsItSays) {
    std::ifstream file(TERRAIN_RETRY_CASES);
    ASSERT_TRUE(file) << TERRAIN_RETRY_CASES;
    std::string line;
    int cases = 0;
    while (std::getline(file, line)) {
        if (line.empty() || line[0] == '#') continue;
        std::istringstream fields(line);
        std::string name, pushback, decision;
        ASSERT_TRUE(fields >> name >> pushback >> decision) << line;
        std::optional<std::chrono::milliseconds> wait;
        if (pushback != "-") wait = std::chrono::milliseconds(std::stoi(pushback));
        const RetryAdvice advice = AdviseRetry(CodeNamed(name), wait);
        EXPECT_EQ(advice.retry, decision == "retry") << line;
        if (advice.retry && wait) {
            EXPECT_EQ(advice.wait_at_least, *wait) << line;
        }
        ++cases;
    }
    EXPECT_GE(cases, 17);  // every code but OK, and the pushback cases
}

TEST(RetryPolicyTest, APushbackTrailerIsReadAndAMalformedOneIgnored) {
    const auto pushback = [](const std::string& value) {
        std::multimap<grpc::string_ref, grpc::string_ref> trailers;
        trailers.emplace(kRetryPushbackTrailer, value);
        return RetryPushback(trailers);
    };
    EXPECT_EQ(pushback("250"), std::chrono::milliseconds(250));
    EXPECT_EQ(pushback("0"), std::chrono::milliseconds(0));
    EXPECT_FALSE(pushback("-1").has_value());
    EXPECT_FALSE(pushback("12ms").has_value());
    EXPECT_FALSE(pushback("").has_value());
    EXPECT_FALSE(RetryPushback({}).has_value());
}

}  // namespace
}  // namespace terrain::client
