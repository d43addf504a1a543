// Result<T> (rtfgo/status.h): reading the value of an error Result is defined
// behaviour - a value-initialized T, the status still the error - not a read
// of an empty std::optional's storage (issue 15, finding 12).
#include <gtest/gtest.h>

#include <cstring>
#include <new>
#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo {
namespace {

// Builds the Result in storage full of garbage, so reading never-constructed
// storage shows up as garbage instead of happening to read zeros.
template <class T, class F>
void onGarbage(F check) {
  alignas(Result<T>) unsigned char buf[sizeof(Result<T>)];
  std::memset(buf, 0x5a, sizeof buf);
  auto* r = new (buf) Result<T>(Status(StatusCode::kNotFound, "none"));
  check(*r);
  r->~Result<T>();
}

TEST(StatusResult, ValueOfAnErrorIsAValueInitializedFallback) {
  onGarbage<int>([](Result<int>& r) {
    EXPECT_FALSE(r.ok());
    EXPECT_EQ(r.value(), 0);
    EXPECT_EQ(std::as_const(r).value(), 0);
    EXPECT_FALSE(r.ok());  // reading the fallback does not make it a value
    EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  });
  onGarbage<std::string>([](Result<std::string>& r) {
    EXPECT_TRUE(r.value().empty());
    EXPECT_TRUE(r->empty());
    EXPECT_TRUE(std::move(r).value().empty());
  });
  onGarbage<std::vector<double>>([](Result<std::vector<double>>& r) { EXPECT_EQ(std::as_const(r)->size(), 0u); });
}

TEST(StatusResult, AnOkStatusWithoutAValueIsAnError) {
  Result<int> r{Status::Ok()};
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInternal);
  EXPECT_EQ(r.value(), 0);
  Result<int> v{7};
  EXPECT_TRUE(v.ok());
  EXPECT_EQ(v.value(), 7);
}

}  // namespace
}  // namespace rtfgo
