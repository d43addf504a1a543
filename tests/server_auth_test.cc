// Bearer token check (server/auth.h; issue 15, finding 12): only the exact
// "Bearer <token>" header matches, and the comparison reads every byte of the
// configured token whatever the header holds (no early exit at the first
// differing byte, so response time does not reveal a correct prefix).
#include <gtest/gtest.h>

#include <string>

#include "server/auth.h"

namespace rtfgo::server {
namespace {

TEST(ServerAuth, OnlyTheExactBearerHeaderMatches) {
  const std::string token = "s3cret-token";
  EXPECT_TRUE(bearerTokenMatches("Bearer s3cret-token", token));
  for (const char* wrong :
       {"", "Bearer", "Bearer ", "Bearer s3cret-toke", "Bearer s3cret-tokenX", "Bearer S3cret-token",
        "bearer s3cret-token", "Basic s3cret-token", "Bearer  s3cret-token", "s3cret-token", "Bearer s3cret-tokeN",
        "Xearer s3cret-token"}) {
    EXPECT_FALSE(bearerTokenMatches(wrong, token)) << "'" << wrong << "'";
  }
  EXPECT_FALSE(bearerTokenMatches("Bearer ", ""));  // no token configured never matches here
  EXPECT_TRUE(constantTimeEquals("abc", "abc"));
  EXPECT_FALSE(constantTimeEquals("abc", "abd"));
  EXPECT_FALSE(constantTimeEquals("abc", "ab"));
  EXPECT_FALSE(constantTimeEquals(std::string("a\0c", 3), std::string("a\0d", 3)));
}

}  // namespace
}  // namespace rtfgo::server
