#include "server/batch_codec.h"

#include <cstring>
#include <nlohmann/json.hpp>

#include "server/json_codec_raw.h"

namespace rtfgo::server {

namespace {

// Version 2 appends the tightly coupled part (observation epochs, navigation) as
// the API's own JSON (json_codec_raw.h: doubles round-trip exactly), length-prefixed;
// version 1 payloads (no such part) are still read.
constexpr std::uint8_t kVersion = 2;

std::string rawPart(const IngestBatch& b) {
  nlohmann::ordered_json j = nlohmann::ordered_json::object();
  json_codec::rawGnssJson(b, &j);
  return j.empty() ? std::string() : j.dump();
}

struct Writer {
  std::string out;
  void raw(const void* p, std::size_t n) { out.append(static_cast<const char*>(p), n); }
  void u8(std::uint8_t v) { raw(&v, 1); }
  void i64(std::int64_t v) { raw(&v, sizeof v); }
  void u32(std::uint32_t v) { raw(&v, sizeof v); }
  void f64(double v) { raw(&v, sizeof v); }
  void vec(const Eigen::Vector3d& v) { raw(v.data(), 3 * sizeof(double)); }
  void mat(const Eigen::Matrix3d& m) { raw(m.data(), 9 * sizeof(double)); }
};

struct Reader {
  const std::string& in;
  std::size_t at = 0;
  bool ok = true;
  void raw(void* p, std::size_t n) {
    if (!ok || in.size() - at < n) {
      ok = false;
      return;
    }
    std::memcpy(p, in.data() + at, n);
    at += n;
  }
  std::uint8_t u8() {
    std::uint8_t v = 0;
    raw(&v, 1);
    return v;
  }
  std::int64_t i64() {
    std::int64_t v = 0;
    raw(&v, sizeof v);
    return v;
  }
  std::uint32_t u32() {
    std::uint32_t v = 0;
    raw(&v, sizeof v);
    return v;
  }
  double f64() {
    double v = 0;
    raw(&v, sizeof v);
    return v;
  }
  void vec(Eigen::Vector3d* v) { raw(v->data(), 3 * sizeof(double)); }
  void mat(Eigen::Matrix3d* m) { raw(m->data(), 9 * sizeof(double)); }
};

constexpr std::size_t kImuBytes = 8 + 6 * 8;
constexpr std::size_t kGnssBytes = 8 + 3 * 8 + 9 * 8 + 4 + 4 + 1 + 3 * 8 + 9 * 8;

struct Fnv {
  std::uint64_t h = 1469598103934665603ULL;
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  void add(double v) { add(&v, sizeof v); }
  void add(std::int64_t v) { add(&v, sizeof v); }
  void add(const Eigen::Vector3d& v) { add(v.data(), 3 * sizeof(double)); }
  void add(const Eigen::Matrix3d& m) { add(m.data(), 9 * sizeof(double)); }
};

}  // namespace

std::string encodeBatch(const IngestBatch& b) {
  Writer w;
  w.out.reserve(1 + 1 + 8 + b.imu.size() * kImuBytes + b.gnss.size() * kGnssBytes);
  w.u8(kVersion);
  w.u8(b.end_of_stream ? 1 : 0);
  w.u32(static_cast<std::uint32_t>(b.imu.size()));
  w.u32(static_cast<std::uint32_t>(b.gnss.size()));
  for (const ImuSample& s : b.imu) {
    w.i64(s.t_ns);
    w.vec(s.f_b);
    w.vec(s.w_b);
  }
  for (const GnssFix& g : b.gnss) {
    w.i64(g.t_ns);
    w.f64(g.lat_deg);
    w.f64(g.lon_deg);
    w.f64(g.h_m);
    w.mat(g.cov_enu_m2);
    w.u32(static_cast<std::uint32_t>(g.quality));
    w.u32(static_cast<std::uint32_t>(g.num_sats));
    w.u8(g.has_velocity ? 1 : 0);
    w.vec(g.v_enu_mps);
    w.mat(g.cov_v_enu_m2ps2);
  }
  const std::string raw = rawPart(b);
  w.u32(static_cast<std::uint32_t>(raw.size()));
  w.raw(raw.data(), raw.size());
  return std::move(w.out);
}

Result<IngestBatch> decodeBatch(const std::string& payload) {
  Reader r{payload};
  const std::uint8_t version = r.u8();
  if (r.ok && version != kVersion && version != 1) {
    return Status(StatusCode::kParseError,
                  "stored batch: version " + std::to_string(version) + ", expected 1 or " + std::to_string(kVersion));
  }
  IngestBatch b;
  b.end_of_stream = r.u8() != 0;
  const std::uint32_t n_imu = r.u32(), n_gnss = r.u32();
  // Sizes first: a corrupted count must not allocate gigabytes.
  const std::size_t samples_bytes =
      static_cast<std::size_t>(n_imu) * kImuBytes + static_cast<std::size_t>(n_gnss) * kGnssBytes;
  const std::size_t rest = r.ok ? payload.size() - r.at : 0;
  if (!r.ok || (version == 1 ? rest != samples_bytes : rest < samples_bytes + 4)) {
    return Status(StatusCode::kParseError, "stored batch: size does not match its sample counts");
  }
  b.imu.resize(n_imu);
  for (ImuSample& s : b.imu) {
    s.t_ns = r.i64();
    r.vec(&s.f_b);
    r.vec(&s.w_b);
  }
  b.gnss.resize(n_gnss);
  for (GnssFix& g : b.gnss) {
    g.t_ns = r.i64();
    g.lat_deg = r.f64();
    g.lon_deg = r.f64();
    g.h_m = r.f64();
    r.mat(&g.cov_enu_m2);
    g.quality = static_cast<int>(r.u32());
    g.num_sats = static_cast<int>(r.u32());
    g.has_velocity = r.u8() != 0;
    r.vec(&g.v_enu_mps);
    r.mat(&g.cov_v_enu_m2ps2);
  }
  if (!r.ok) return Status(StatusCode::kParseError, "stored batch: truncated");
  if (version >= 2) {
    const std::uint32_t n_raw = r.u32();
    if (!r.ok || payload.size() - r.at != n_raw) {
      return Status(StatusCode::kParseError, "stored batch: size does not match its raw GNSS part");
    }
    if (n_raw > 0) {
      const nlohmann::ordered_json j = nlohmann::ordered_json::parse(payload.substr(r.at), nullptr, false);
      ServiceError err;
      if (j.is_discarded() || !j.is_object() || !json_codec::parseRawGnss(j, &b, &err)) {
        return Status(StatusCode::kParseError, "stored batch: raw GNSS part: " + err.message);
      }
    }
  }
  return b;
}

std::uint64_t batchDigest(const IngestBatch& b) {
  Fnv f;
  for (const ImuSample& s : b.imu) {
    f.add(s.t_ns);
    f.add(s.f_b);
    f.add(s.w_b);
  }
  f.add(static_cast<std::int64_t>(-1));
  for (const GnssFix& g : b.gnss) {
    f.add(g.t_ns);
    f.add(g.lat_deg);
    f.add(g.lon_deg);
    f.add(g.h_m);
    f.add(g.cov_enu_m2);
    f.add(static_cast<std::int64_t>(g.quality * 1000 + g.num_sats));
    if (g.has_velocity) {
      f.add(g.v_enu_mps);
      f.add(g.cov_v_enu_m2ps2);
    }
  }
  f.add(static_cast<std::int64_t>(b.end_of_stream));
  const std::string raw = rawPart(b);
  f.add(raw.data(), raw.size());
  return f.h;
}

}  // namespace rtfgo::server
