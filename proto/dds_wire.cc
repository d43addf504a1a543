#include "proto/dds_wire.h"

#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

namespace rtfgo::dds_wire {

dds_qos_t* inputQos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_SECS(1));
  dds_qset_history(q, DDS_HISTORY_KEEP_ALL, 0);
  // Bounded memory: a full reader makes reliable writers wait (back-pressure, no loss).
  dds_qset_resource_limits(q, 65536, 4096, 256);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

dds_qos_t* outputQos(int history_depth) {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, history_depth);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  return q;
}

std::string embeddedConfigXml(const NetworkConfig& net) {
  std::ostringstream x;
  x << "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"" << net.interface_name
    << "\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    << "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>100</MaxAutoParticipantIndex>"
    << "<Peers><Peer address=\"" << net.peer << "\"/></Peers></Discovery></Domain></CycloneDDS>";
  return x.str();
}

Result<std::unique_ptr<Participant>> Participant::create(int domain_id, const NetworkConfig& net) {
  if (domain_id < 0 || domain_id > 232) {
    return Status(StatusCode::kInvalidArgument, "DDS domain id " + std::to_string(domain_id) + " outside 0..232");
  }
  std::string xml = embeddedConfigXml(net);
  if (!net.config_file.empty()) {
    std::ifstream in(net.config_file);
    if (!in) return Status(StatusCode::kIoError, "cannot read DDS config file '" + net.config_file + "'");
    std::ostringstream ss;
    ss << in.rdbuf();
    xml = ss.str();
  }
  std::unique_ptr<Participant> p(new Participant());
  p->domain_id_ = static_cast<dds_domainid_t>(domain_id);
  const dds_entity_t d = dds_create_domain(p->domain_id_, xml.c_str());
  if (d > 0) {
    p->domain_ = d;
  } else if (d != DDS_RETCODE_PRECONDITION_NOT_MET) {  // "already exists" = created earlier in this process
    return Status(StatusCode::kIoError, "dds_create_domain(" + std::to_string(domain_id) + ") failed (interface '" +
                                            net.interface_name + "'?): " + dds_strretcode(d));
  }
  p->participant_ = dds_create_participant(p->domain_id_, nullptr, nullptr);
  if (p->participant_ < 0) {
    return Status(StatusCode::kIoError, std::string("dds_create_participant: ") + dds_strretcode(p->participant_));
  }
  return p;
}

Participant::~Participant() {
  if (participant_ > 0) dds_delete(participant_);
  if (domain_ > 0) {
    // Another participant of this process may still live in the domain (a
    // client next to the server): then the domain stays until the process ends.
    dds_entity_t children[1];
    if (dds_get_children(domain_, children, 1) == 0) dds_delete(domain_);
  }
}

dds_entity_t createTopic(dds_entity_t participant, const dds_topic_descriptor_t* desc, const char* name) {
  return dds_create_topic(participant, desc, name, nullptr, nullptr);
}

namespace {
template <class F>
bool pollUntil(double timeout_s, F matched) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    if (matched()) return true;
    if (std::chrono::steady_clock::now() >= end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}
}  // namespace

bool waitPublicationMatched(dds_entity_t writer, double timeout_s) {
  return pollUntil(timeout_s, [writer] {
    dds_publication_matched_status_t st;
    return dds_get_publication_matched_status(writer, &st) == DDS_RETCODE_OK && st.current_count > 0;
  });
}

bool waitSubscriptionMatched(dds_entity_t reader, double timeout_s) {
  return pollUntil(timeout_s, [reader] {
    dds_subscription_matched_status_t st;
    return dds_get_subscription_matched_status(reader, &st) == DDS_RETCODE_OK && st.current_count > 0;
  });
}

void copyString(char* dst, std::size_t capacity, const std::string& s) {
  if (capacity == 0) return;
  std::strncpy(dst, s.c_str(), capacity - 1);
  dst[capacity - 1] = '\0';
}

namespace {
rtfgo_dds_Vec3 vec(const Eigen::Vector3d& v) { return rtfgo_dds_Vec3{v.x(), v.y(), v.z()}; }
Eigen::Vector3d vec(const rtfgo_dds_Vec3& v) { return {v.x, v.y, v.z}; }
void toRowMajor(const Eigen::Matrix3d& m, double* a) {
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) a[3 * r + k] = m(r, k);
  }
}
Eigen::Matrix3d fromRowMajor(const double* a) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) m(r, k) = a[3 * r + k];
  }
  return m;
}
Eigen::Vector3d sd(const Eigen::Matrix3d& c) { return c.diagonal().cwiseMax(0.0).cwiseSqrt(); }
}  // namespace

rtfgo_dds_ImuSample toDds(const ImuSample& s) { return rtfgo_dds_ImuSample{s.t_ns, vec(s.f_b), vec(s.w_b)}; }

ImuSample fromDds(const rtfgo_dds_ImuSample& s) {
  ImuSample o;
  o.t_ns = s.t_ns;
  o.f_b = vec(s.f_b);
  o.w_b = vec(s.w_b);
  return o;
}

rtfgo_dds_GnssFix toDds(const GnssFix& f) {
  rtfgo_dds_GnssFix m;
  std::memset(&m, 0, sizeof m);
  m.t_ns = f.t_ns;
  m.lat_deg = f.lat_deg;
  m.lon_deg = f.lon_deg;
  m.h_m = f.h_m;
  toRowMajor(f.cov_enu_m2, m.cov_enu_m2);
  m.quality = f.quality;
  m.num_sats = f.num_sats;
  m.has_velocity = f.has_velocity;
  m.v_enu_mps = vec(f.v_enu_mps);
  toRowMajor(f.cov_v_enu_m2ps2, m.cov_v_enu_m2ps2);
  return m;
}

GnssFix fromDds(const rtfgo_dds_GnssFix& f) {
  GnssFix g;
  g.t_ns = f.t_ns;
  g.lat_deg = f.lat_deg;
  g.lon_deg = f.lon_deg;
  g.h_m = f.h_m;
  g.cov_enu_m2 = fromRowMajor(f.cov_enu_m2);
  g.quality = f.quality;
  g.num_sats = f.num_sats;
  g.has_velocity = f.has_velocity;
  g.v_enu_mps = vec(f.v_enu_mps);
  g.cov_v_enu_m2ps2 = fromRowMajor(f.cov_v_enu_m2ps2);
  return g;
}

// Own name tables (not rtfgo::toString) so this library needs no rtfgo library.
const char* statusName(EstimateStatus s) {
  switch (s) {
    case EstimateStatus::kInitializing: return "initializing";
    case EstimateStatus::kFused: return "fused";
    case EstimateStatus::kPropagating: return "propagating";
    case EstimateStatus::kNoSolution: return "no_solution";
  }
  return "no_solution";
}

const char* kindName(EstimateKind k) {
  switch (k) {
    case EstimateKind::kCurrent: return "current";
    case EstimateKind::kSmoothed: return "smoothed";
    case EstimateKind::kFinal: return "final";
  }
  return "current";
}

bool parseEstimateStatus(const char* s, EstimateStatus* out) {
  for (EstimateStatus v : {EstimateStatus::kInitializing, EstimateStatus::kFused, EstimateStatus::kPropagating,
                           EstimateStatus::kNoSolution}) {
    if (std::strcmp(s, statusName(v)) == 0) {
      *out = v;
      return true;
    }
  }
  return false;
}

bool parseEstimateKind(const char* s, EstimateKind* out) {
  for (EstimateKind v : {EstimateKind::kCurrent, EstimateKind::kSmoothed, EstimateKind::kFinal}) {
    if (std::strcmp(s, kindName(v)) == 0) {
      *out = v;
      return true;
    }
  }
  return false;
}

rtfgo_dds_Estimate toDds(const Estimate& e, const std::string& vehicle_id, std::uint64_t seq) {
  rtfgo_dds_Estimate m;
  std::memset(&m, 0, sizeof m);
  copyString(m.vehicle_id, vehicle_id);
  m.seq = seq;
  copyString(m.kind, kindName(e.kind));
  copyString(m.status, statusName(e.status));
  m.t_ns = e.t_ns;
  m.state_id = e.state_id;
  m.lat_deg = e.lat_deg;
  m.lon_deg = e.lon_deg;
  m.h_m = e.h_m;
  m.p_w_b_enu_m = vec(e.p_w_b);
  m.v_w_enu_mps = vec(e.v_w);
  m.q_w_b_xyzw[0] = e.q_w_b.x();
  m.q_w_b_xyzw[1] = e.q_w_b.y();
  m.q_w_b_xyzw[2] = e.q_w_b.z();
  m.q_w_b_xyzw[3] = e.q_w_b.w();
  m.sd_p_enu_m = vec(sd(e.cov_p_m2));
  m.sd_v_enu_mps = vec(sd(e.cov_v_m2ps2));
  m.sd_theta_rad = vec(sd(e.cov_theta_rad2));
  m.latency.measurement_t_ns = e.latency.measurement_t_ns;
  m.latency.solve_time_s = e.latency.solve_time_s;
  m.latency.iterations = e.latency.iterations;
  m.latency.window_size = e.latency.window_size;
  m.latency.tau = e.latency.tau;
  m.latency.lag_s = e.latency.lag_s;
  m.latency.refined_epochs = e.latency.refined_epochs;
  m.latency.since_last_fix_s = e.latency.since_last_fix_s;
  m.latency.fixes_rejected = e.latency.fixes_rejected;
  m.b_a_mps2 = vec(e.b_a);
  m.b_g_radps = vec(e.b_g);
  toRowMajor(e.cov_p_m2, m.cov_p_enu_m2);
  toRowMajor(e.cov_v_m2ps2, m.cov_v_enu_m2ps2);
  toRowMajor(e.cov_theta_rad2, m.cov_theta_rad2);
  m.gnss_quality = e.gnss_quality;
  // As HTTP's null integrity object: no state behind it (initializing, or
  // no_solution with a zero covariance), no integrity ("", 0 m).
  const bool solved = e.status != EstimateStatus::kInitializing &&
                      !(e.status == EstimateStatus::kNoSolution && e.cov_p_m2.isZero(0.0));
  if (solved) {
    copyString(m.integrity, e.integrity.degraded ? "degraded" : "nominal");
    m.protection_h_m = e.integrity.protection_h_m;
    m.protection_v_m = e.integrity.protection_v_m;
  }
  return m;
}

Estimate fromDds(const rtfgo_dds_Estimate& m) {
  Estimate e;
  if (!parseEstimateKind(m.kind, &e.kind)) e.kind = EstimateKind::kCurrent;
  if (!parseEstimateStatus(m.status, &e.status)) e.status = EstimateStatus::kNoSolution;
  e.t_ns = m.t_ns;
  e.state_id = m.state_id;
  e.lat_deg = m.lat_deg;
  e.lon_deg = m.lon_deg;
  e.h_m = m.h_m;
  e.p_w_b = vec(m.p_w_b_enu_m);
  e.v_w = vec(m.v_w_enu_mps);
  e.q_w_b = Eigen::Quaterniond(m.q_w_b_xyzw[3], m.q_w_b_xyzw[0], m.q_w_b_xyzw[1], m.q_w_b_xyzw[2]);
  e.b_a = vec(m.b_a_mps2);
  e.b_g = vec(m.b_g_radps);
  e.cov_p_m2 = fromRowMajor(m.cov_p_enu_m2);
  e.cov_v_m2ps2 = fromRowMajor(m.cov_v_enu_m2ps2);
  e.cov_theta_rad2 = fromRowMajor(m.cov_theta_rad2);
  e.gnss_quality = m.gnss_quality;
  e.latency.measurement_t_ns = m.latency.measurement_t_ns;
  e.latency.solve_time_s = m.latency.solve_time_s;
  e.latency.iterations = m.latency.iterations;
  e.latency.window_size = m.latency.window_size;
  e.latency.tau = m.latency.tau;
  e.latency.lag_s = m.latency.lag_s;
  e.latency.refined_epochs = m.latency.refined_epochs;
  e.latency.since_last_fix_s = m.latency.since_last_fix_s;
  e.latency.fixes_rejected = m.latency.fixes_rejected;
  // Anything but "degraded" (also a peer without the field) reads as nominal.
  e.integrity.degraded = std::strcmp(m.integrity, "degraded") == 0;
  e.integrity.protection_h_m = m.protection_h_m;
  e.integrity.protection_v_m = m.protection_v_m;
  return e;
}

}  // namespace rtfgo::dds_wire
