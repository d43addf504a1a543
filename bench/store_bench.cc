// The session store's write rate (server/sqlite_store.h): batches of the
// load tester's size (~590 bytes: 10 IMU samples) appended by 1..32 writers at
// once, synchronous FULL (an fsync per commit, shared by the writers waiting
// for it) and NORMAL. Items = stored batches. The directory is under /tmp.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <thread>
#include <vector>

#include "server/sqlite_store.h"

namespace {

using rtfgo::server::SqliteStore;
using rtfgo::server::SqliteStoreOptions;

void BM_StoreAppend(benchmark::State& state) {
  const bool full = state.range(0) == 1;
  const int writers = static_cast<int>(state.range(1));
  const std::string dir = "/tmp/rtfgo_store_bench_" + std::to_string(getpid());
  (void)std::system(("rm -rf '" + dir + "'").c_str());
  auto opened = SqliteStore::open(
      dir, {full ? SqliteStoreOptions::Sync::kFull : SqliteStoreOptions::Sync::kNormal, 2.0});
  if (!opened.ok()) {
    state.SkipWithError(opened.status().message().c_str());
    return;
  }
  SqliteStore& store = *opened.value();
  std::vector<std::int64_t> keys;
  for (int w = 0; w < writers; ++w) keys.push_back(store.createSession("bench", "{}", 1).value());
  const std::string payload(590, 'x');
  const int per_writer = full ? 20 : 200;
  std::uint64_t seq = 0;
  for (auto _ : state) {
    std::vector<std::thread> threads;
    for (int w = 0; w < writers; ++w) {
      threads.emplace_back([&, w, base = seq] {
        for (int i = 1; i <= per_writer; ++i) {
          (void)store.appendBatch(keys[static_cast<std::size_t>(w)], {base + static_cast<std::uint64_t>(i), i, payload});
        }
      });
    }
    for (std::thread& t : threads) t.join();
    seq += static_cast<std::uint64_t>(per_writer);
  }
  state.SetItemsProcessed(state.iterations() * writers * per_writer);
  state.counters["rows_per_commit"] =
      static_cast<double>(store.counters().batches_written) / static_cast<double>(store.counters().commits);
  opened.value().reset();
  (void)std::system(("rm -rf '" + dir + "'").c_str());
}
BENCHMARK(BM_StoreAppend)
    ->ArgNames({"full", "writers"})
    ->ArgsProduct({{1, 0}, {1, 8, 32}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
