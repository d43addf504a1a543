#include "server/json_codec_raw.h"

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <utility>
#include <vector>

#include "gnss/rinex_text.h"
#include "server/json_fields.h"

namespace rtfgo::server::json_codec {
namespace {

using json = nlohmann::ordered_json;
using namespace json_fields;  // NOLINT(google-build-using-namespace): the shared field readers

bool getSatellite(const json& obj, const std::string& at, gnss::SatelliteId* sat, ServiceError* err) {
  const auto it = obj.find("sat");
  if (it == obj.end()) {
    *err = bad(at + "sat", "missing field");
    return false;
  }
  if (!it->is_string() || !gnss::rinex::parseSatelliteId(it->get<std::string>(), sat) || sat->prn <= 0) {
    *err = bad(at + "sat", "must be a RINEX satellite id such as \"G05\" or \"C13\"");
    return false;
  }
  return true;
}

bool checkKeys(const json& obj, const std::string& at, std::initializer_list<const char*> keys, ServiceError* err) {
  for (const auto& kv : obj.items()) {
    bool known = !kv.key().empty() && kv.key()[0] == '_';
    for (const char* k : keys) known = known || kv.key() == k;
    if (!known) {
      *err = bad(at + kv.key(), "unknown field");
      return false;
    }
  }
  return true;
}

bool getInt(const json& obj, const char* key, const std::string& at, int* out, ServiceError* err) {
  const auto it = obj.find(key);
  if (it == obj.end()) return true;
  if (!it->is_number_integer() || (it->is_number_unsigned() && it->get<std::uint64_t>() > 100000) ||
      it->get<std::int64_t>() < -100000 || it->get<std::int64_t>() > 100000) {
    *err = bad(at + key, "must be an integer in [-100000, 100000]");
    return false;
  }
  *out = static_cast<int>(it->get<std::int64_t>());
  return true;
}

bool getTimeNs(const json& obj, const char* key, const std::string& at, TimeNs* out, ServiceError* err) {
  const auto it = obj.find(key);
  if (it == obj.end()) {
    *err = bad(at + key, "missing field");
    return false;
  }
  if (!it->is_number_integer() ||
      (it->is_number_unsigned() && it->get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))) {
    *err = bad(at + key, "must be an integer (GPS ns)");
    return false;
  }
  *out = it->get<std::int64_t>();
  // The range of every other time of the API (validateBatch): no overflow in t − toe.
  if (*out <= 0 || *out > 4'000'000'000'000'000'000) {
    *err = invalid(at + key, "out of range (0 < t_ns <= 4e18)");
    return false;
  }
  return true;
}

bool parseEpoch(const json& j, const std::string& at, gnss::ObservationEpoch* ep, ServiceError* err) {
  if (!j.is_object()) {
    *err = bad(at, "must be an object");
    return false;
  }
  if (!checkKeys(j, at + ".", {"t_ns", "t_s", "sats"}, err) || !getTime(j, at + ".", &ep->t_ns, err)) return false;
  const auto sats = j.find("sats");
  if (sats == j.end() || !sats->is_array()) {
    *err = bad(at + ".sats", "must be an array");
    return false;
  }
  ep->sats.resize(sats->size());
  for (std::size_t i = 0; i < sats->size(); ++i) {
    const json& s = (*sats)[i];
    const std::string p = at + ".sats[" + std::to_string(i) + "].";
    gnss::SatelliteObservation& o = ep->sats[i];
    if (!s.is_object()) {
      *err = bad(p, "must be an object");
      return false;
    }
    if (!checkKeys(s, p, {"sat", "pseudorange_m", "doppler_hz", "carrier_cycles", "cn0_dbhz", "lli"}, err) ||
        !getSatellite(s, p, &o.sat, err) || !getNumber(s, "pseudorange_m", p, &o.pseudorange_m, err) ||
        !getNumber(s, "doppler_hz", p, &o.doppler_hz, err, false) ||
        !getNumber(s, "carrier_cycles", p, &o.carrier_cycles, err, false) ||
        !getNumber(s, "cn0_dbhz", p, &o.cn0_dbhz, err, false) || !getInt(s, "lli", p, &o.lli, err)) {
      return false;
    }
    if (!(o.pseudorange_m > 1e6 && o.pseudorange_m < 1e8)) {
      *err = invalid(p + "pseudorange_m", "out of range (1e6 .. 1e8 m)");
      return false;
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (ep->sats[k].sat == o.sat) {
        *err = invalid(p + "sat", "satellite repeated in one epoch");
        return false;
      }
    }
  }
  return true;
}

// Keplerian fields: (JSON key, member) pairs, all required numbers.
using KeplerField = std::pair<const char*, double gnss::KeplerEphemeris::*>;
const std::array<KeplerField, 19>& keplerFields() {
  using K = gnss::KeplerEphemeris;
  static const std::array<KeplerField, 19> f = {{{"toe_sow_s", &K::toe_sow_s},
                                                 {"af0_s", &K::af0_s},
                                                 {"af1", &K::af1},
                                                 {"af2_per_s", &K::af2_per_s},
                                                 {"sqrt_a", &K::sqrt_a},
                                                 {"e", &K::e},
                                                 {"i0", &K::i0},
                                                 {"idot", &K::idot},
                                                 {"omega0", &K::omega0},
                                                 {"omega_dot", &K::omega_dot},
                                                 {"omega", &K::omega},
                                                 {"m0", &K::m0},
                                                 {"delta_n", &K::delta_n},
                                                 {"cuc", &K::cuc},
                                                 {"cus", &K::cus},
                                                 {"crc", &K::crc},
                                                 {"crs", &K::crs},
                                                 {"cic", &K::cic},
                                                 {"cis", &K::cis}}};
  return f;
}

bool parseEphemeris(const json& j, const std::string& at, gnss::KeplerEphemeris* k, ServiceError* err) {
  if (!j.is_object()) {
    *err = bad(at, "must be an object");
    return false;
  }
  const std::string p = at + ".";
  for (const auto& kv : j.items()) {
    const std::string& key = kv.key();
    bool known = key == "sat" || key == "toc_ns" || key == "toe_ns" || key == "iode" || key == "iodc" ||
                 key == "health" || key == "ura_m" || key == "tgd_s" || (!key.empty() && key[0] == '_');
    for (const KeplerField& f : keplerFields()) known = known || key == f.first;
    if (!known) {
      *err = bad(p + key, "unknown field");
      return false;
    }
  }
  if (!getSatellite(j, p, &k->sat, err) || !getTimeNs(j, "toc_ns", p, &k->toc_ns, err) ||
      !getTimeNs(j, "toe_ns", p, &k->toe_ns, err)) {
    return false;
  }
  for (const KeplerField& f : keplerFields()) {
    if (!getNumber(j, f.first, p, &(k->*f.second), err)) return false;
  }
  if (!getInt(j, "iode", p, &k->iode, err) || !getInt(j, "iodc", p, &k->iodc, err) ||
      !getInt(j, "health", p, &k->health, err) || !getNumber(j, "ura_m", p, &k->ura_m, err, false)) {
    return false;
  }
  if (const auto tgd = j.find("tgd_s"); tgd != j.end()) {
    if (!tgd->is_array() || tgd->size() != 2 || !number((*tgd)[0], &k->tgd_s[0]) || !number((*tgd)[1], &k->tgd_s[1])) {
      *err = bad(p + "tgd_s", "must be an array of 2 numbers");
      return false;
    }
    if (!std::isfinite(k->tgd_s[0]) || !std::isfinite(k->tgd_s[1])) {
      *err = invalid(p + "tgd_s", "non-finite value");
      return false;
    }
  }
  // The same plausibility the RINEX reader applies (rinex_nav.h).
  // Upper bound: a GEO's 6493 m^1/2 with margin.
  if (!(k->sqrt_a >= 1000.0 && k->sqrt_a <= 7000.0) || !(k->e >= 0.0 && k->e < 1.0)) {
    *err = invalid(p + "sqrt_a", "implausible orbit (sqrt_a outside [1000, 7000] m^1/2 or e outside [0, 1))");
    return false;
  }
  return true;
}

bool parseKlobuchar(const json& j, const std::string& at, gnss::KlobucharCoefficients* c, ServiceError* err) {
  if (!j.is_object() || !checkKeys(j, at + ".", {"alpha", "beta"}, err)) {
    if (err->message.empty()) *err = bad(at, "must be an object with alpha and beta");
    return false;
  }
  for (const char* key : {"alpha", "beta"}) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_array() || it->size() != 4) {
      *err = bad(at + "." + key, "must be an array of 4 numbers");
      return false;
    }
    std::array<double, 4>& dst = std::string(key) == "alpha" ? c->alpha : c->beta;
    for (std::size_t i = 0; i < 4; ++i) {
      if (!number((*it)[i], &dst[i]) || !std::isfinite(dst[i])) {
        *err = bad(at + "." + key, "must be an array of 4 finite numbers");
        return false;
      }
    }
  }
  c->valid = true;
  return true;
}

}  // namespace

bool parseRawGnss(const json& batch, IngestBatch* b, ServiceError* err) {
  if (const auto obs = batch.find("observations"); obs != batch.end()) {
    if (!obs->is_array()) {
      *err = bad("observations", "must be an array");
      return false;
    }
    b->observations.resize(obs->size());
    for (std::size_t i = 0; i < obs->size(); ++i) {
      if (!parseEpoch((*obs)[i], "observations[" + std::to_string(i) + "]", &b->observations[i], err)) return false;
    }
  }
  if (const auto eph = batch.find("ephemerides"); eph != batch.end()) {
    if (!eph->is_array()) {
      *err = bad("ephemerides", "must be an array");
      return false;
    }
    b->navigation.ephemerides.resize(eph->size());
    for (std::size_t i = 0; i < eph->size(); ++i) {
      if (!parseEphemeris((*eph)[i], "ephemerides[" + std::to_string(i) + "]", &b->navigation.ephemerides[i], err)) {
        return false;
      }
    }
  }
  if (const auto iono = batch.find("ionosphere"); iono != batch.end()) {
    if (!iono->is_object() || !checkKeys(*iono, "ionosphere.", {"gps", "bds"}, err)) {
      if (err->message.empty()) *err = bad("ionosphere", "must be an object");
      return false;
    }
    if (iono->contains("gps") && !parseKlobuchar((*iono)["gps"], "ionosphere.gps", &b->navigation.gps_iono, err)) {
      return false;
    }
    if (iono->contains("bds") && !parseKlobuchar((*iono)["bds"], "ionosphere.bds", &b->navigation.bds_iono, err)) {
      return false;
    }
  }
  return true;
}

void rawGnssJson(const IngestBatch& b, json* batch) {
  auto sat = [](const gnss::SatelliteId& s) {
    char buf[8];
    std::snprintf(buf, sizeof buf, "%c%02d", gnss::rinex::letterOf(s.system), s.prn);
    return std::string(buf);
  };
  auto optional = [](json* o, const char* key, double v) {
    if (std::isfinite(v)) (*o)[key] = v;
  };
  if (!b.observations.empty()) {
    json& arr = (*batch)["observations"] = json::array();
    for (const gnss::ObservationEpoch& ep : b.observations) {
      json e = {{"t_ns", ep.t_ns}, {"sats", json::array()}};
      for (const gnss::SatelliteObservation& o : ep.sats) {
        json s = {{"sat", sat(o.sat)}, {"pseudorange_m", o.pseudorange_m}};
        optional(&s, "doppler_hz", o.doppler_hz);
        optional(&s, "carrier_cycles", o.carrier_cycles);
        optional(&s, "cn0_dbhz", o.cn0_dbhz);
        if (o.lli != 0) s["lli"] = o.lli;
        e["sats"].push_back(std::move(s));
      }
      arr.push_back(std::move(e));
    }
  }
  if (!b.navigation.ephemerides.empty()) {
    json& arr = (*batch)["ephemerides"] = json::array();
    for (const gnss::KeplerEphemeris& k : b.navigation.ephemerides) {
      json e = {{"sat", sat(k.sat)}, {"toc_ns", k.toc_ns}, {"toe_ns", k.toe_ns}};
      for (const KeplerField& f : keplerFields()) e[f.first] = k.*f.second;
      e["iode"] = k.iode;
      e["iodc"] = k.iodc;
      e["health"] = k.health;
      e["ura_m"] = k.ura_m;
      e["tgd_s"] = {k.tgd_s[0], k.tgd_s[1]};
      arr.push_back(std::move(e));
    }
  }
  json iono = json::object();
  for (const auto& [key, c] :
       {std::pair<const char*, const gnss::KlobucharCoefficients*>{"gps", &b.navigation.gps_iono},
        {"bds", &b.navigation.bds_iono}}) {
    if (c->valid) iono[key] = {{"alpha", c->alpha}, {"beta", c->beta}};
  }
  if (!iono.empty()) (*batch)["ionosphere"] = std::move(iono);
}

}  // namespace rtfgo::server::json_codec
