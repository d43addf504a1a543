// The DDS reply cache (server/reply_cache.h; issue 15, finding 12): at its
// bound of 4096 clients a new client evicts the least recently used one only -
// a client that just retried keeps its cached reply - instead of wiping every
// client's reply (then every in-flight retry ran its request a second time).
#include <gtest/gtest.h>

#include <string>

#include "server/reply_cache.h"

namespace rtfgo::server {
namespace {

struct Reply {
  int request_id = 0;
};

constexpr std::size_t kClients = 4096;  // the adapter's bound

std::string client(std::size_t i) { return "client-" + std::to_string(i); }

ReplyCache<Reply> full() {
  ReplyCache<Reply> c(kClients);
  for (std::size_t i = 0; i < kClients; ++i) c.insert(client(i)).request_id = static_cast<int>(i) + 1;
  return c;
}

TEST(ServerReplyCache, TheNextClientEvictsTheOldestOnly) {
  ReplyCache<Reply> c = full();
  c.insert(client(kClients)).request_id = 7;
  EXPECT_EQ(c.size(), kClients);
  EXPECT_FALSE(c.contains(client(0)));  // the least recently used
  for (std::size_t i = 1; i <= kClients; ++i) ASSERT_TRUE(c.contains(client(i))) << i;
  EXPECT_EQ(c.find(client(kClients))->request_id, 7);
}

TEST(ServerReplyCache, ARetryKeepsItsReplyPastTheBound) {
  ReplyCache<Reply> c = full();
  ASSERT_NE(c.find(client(0)), nullptr);  // client 0 retries: answered from the cache, now the newest
  c.insert(client(kClients));
  ASSERT_NE(c.find(client(0)), nullptr);
  EXPECT_EQ(c.find(client(0))->request_id, 1);
  EXPECT_FALSE(c.contains(client(1)));  // now the oldest
  EXPECT_EQ(c.size(), kClients);
}

TEST(ServerReplyCache, ANewRequestOfAKnownClientReplacesItsEntry) {
  ReplyCache<Reply> c(2);
  c.insert("a").request_id = 1;
  c.insert("b").request_id = 1;
  EXPECT_EQ(c.insert("a").request_id, 0);  // fresh entry, no eviction
  EXPECT_EQ(c.size(), 2u);
  EXPECT_TRUE(c.contains("b"));
  c.insert("c");  // evicts b: a was used after it
  EXPECT_FALSE(c.contains("b"));
  EXPECT_TRUE(c.contains("a"));
}

}  // namespace
}  // namespace rtfgo::server
