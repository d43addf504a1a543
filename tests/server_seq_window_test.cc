// Sequence-number validation (issue 15, finding 4): a batch whose seq jumps more
// than max_seq_jump (default 256 = the idempotency window) past the session's
// highest seq is refused (409) without moving the session, so one hostile or
// corrupted seq (1000, 2^63-1, 2^64-1) cannot lock out the normal ones; no
// arithmetic on seqs wraps around.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "server/service.h"
#include "server/test_support.h"

namespace rtfgo::server {
namespace {

ServerConfig config() {
  ServerConfig c;
  c.workers = 1;
  c.late_tolerance_s = 0.0;
  return c;
}

SessionSpec spec(const std::string& id) {
  SessionSpec s;
  s.vehicle_id = id;
  return s;
}

IngestBatch withSeq(IngestBatch b, std::uint64_t seq) {
  b.seq = seq;
  return b;
}

TEST(ServerSeqWindow, SeqFarAheadIsRefusedWithoutMovingTheSession) {
  const sim::SimData d = sim::simulate(testing::urbanSim(1, 3.0));
  const std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  Service svc(config(), nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[0], 1)).ok());
  const std::uint64_t kMax = std::numeric_limits<std::uint64_t>::max();
  const std::uint64_t kMaxSigned = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
  for (std::uint64_t hostile : {std::uint64_t{1000}, kMaxSigned, kMax, kMax - 1}) {
    Outcome<IngestAck> r = svc.ingest("v", withSeq(b[1], hostile));
    ASSERT_FALSE(r.ok()) << "seq " << hostile << " accepted";
    EXPECT_EQ(httpStatus(r.error().kind), 409) << hostile;
    EXPECT_EQ(r.error().field, "seq");
    EXPECT_NE(r.error().message.find("max_seq_jump"), std::string::npos) << r.error().message;
  }
  Outcome<SessionInfo> info = svc.getSession("v");
  EXPECT_EQ(info->last_seq, 1u);
  EXPECT_EQ(info->imu_accepted, 10u);
  EXPECT_EQ(info->batches, 1u);
  // The normal next seqs still go through, and a jump within the window is a gap.
  Outcome<IngestAck> two = svc.ingest("v", withSeq(b[1], 2));
  ASSERT_TRUE(two.ok()) << two.error().message;
  EXPECT_EQ(two->imu_accepted, 10u);
  const std::uint64_t within = 2 + config().max_seq_jump;
  ASSERT_TRUE(svc.ingest("v", withSeq(b[2], within)).ok());
  EXPECT_FALSE(svc.ingest("v", withSeq(b[3], within + config().max_seq_jump + 1)).ok());
  EXPECT_EQ(svc.getSession("v")->last_seq, within);
}

TEST(ServerSeqWindow, FirstBatchIsBoundedFromZeroAndTheLimitIsAConfigOption) {
  const sim::SimData d = sim::simulate(testing::urbanSim(2, 2.0));
  const std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  ServerConfig c = config();
  c.max_seq_jump = 8;
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  EXPECT_FALSE(svc.ingest("v", withSeq(b[0], 9)).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[0], 8)).ok());
  EXPECT_FALSE(svc.ingest("v", withSeq(b[1], 17)).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[1], 16)).ok());
  EXPECT_EQ(svc.getSession("v")->last_seq, 16u);
  c.max_seq_jump = 0;
  EXPECT_FALSE(c.validate().ok());
}

// A jump never skips more seqs than the idempotency window remembers (the
// limit in force is the smaller of the two), so the skipped ones stay
// acceptable as late batches; an old seq below the window is a 409, never
// wrapped around.
TEST(ServerSeqWindow, JumpIsBoundedByTheIdempotencyWindow) {
  const sim::SimData d = sim::simulate(testing::urbanSim(2, 2.0));
  const std::vector<IngestBatch> b = testing::makeBatches(d, 10);
  ServerConfig c = config();
  c.idempotency_window = 8;  // max_seq_jump stays at its default (256)
  ASSERT_TRUE(c.validate().ok());
  Service svc(c, nullptr);
  ASSERT_TRUE(svc.createSession(spec("v")).ok());
  EXPECT_FALSE(svc.ingest("v", withSeq(b[0], 9)).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[0], 8)).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[1], 16)).ok());
  ASSERT_TRUE(svc.ingest("v", withSeq(b[2], 9)).ok());  // skipped by the jump: a late batch, taken
  Outcome<IngestAck> old = svc.ingest("v", withSeq(b[3], 1));
  ASSERT_FALSE(old.ok());
  EXPECT_EQ(httpStatus(old.error().kind), 409);
  EXPECT_NE(old.error().message.find("idempotency window"), std::string::npos) << old.error().message;
  EXPECT_EQ(svc.getSession("v")->last_seq, 16u);
}

}  // namespace
}  // namespace rtfgo::server
