#include "tools/experiments/table.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace rtfgo::experiments {
namespace {

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string csvCell(const Cell& c) {
  if (!c.is_number) return csvField(c.text);
  if (!std::isfinite(c.number)) return "";
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.12g", c.number);
  return buf;
}

std::string mdCell(const Cell& c) {
  if (!c.is_number) return c.text;
  if (!std::isfinite(c.number)) return "–";
  char buf[40];
  std::snprintf(buf, sizeof(buf), "%.*f", c.digits, c.number);
  return buf;
}

}  // namespace

std::string toCsv(const Table& t) {
  std::ostringstream o;
  for (std::size_t i = 0; i < t.columns.size(); ++i) o << (i ? "," : "") << csvField(t.columns[i]);
  o << "\n";
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) o << (i ? "," : "") << csvCell(row[i]);
    o << "\n";
  }
  return o.str();
}

nlohmann::json toJson(const Table& t) {
  nlohmann::json j;
  j["id"] = t.id;
  j["title"] = t.title;
  j["columns"] = t.columns;
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : t.rows) {
    nlohmann::json r = nlohmann::json::object();
    for (std::size_t i = 0; i < row.size() && i < t.columns.size(); ++i) {
      const Cell& c = row[i];
      r[t.columns[i]] = c.is_number ? (std::isfinite(c.number) ? nlohmann::json(c.number) : nlohmann::json(nullptr))
                                    : nlohmann::json(c.text);
    }
    rows.push_back(r);
  }
  j["rows"] = rows;
  return j;
}

std::string toMarkdown(const Table& t) {
  std::ostringstream o;
  if (!t.title.empty()) o << "**" << t.title << "**\n\n";
  o << "|";
  for (const std::string& c : t.columns) o << " " << c << " |";
  o << "\n|";
  for (std::size_t i = 0; i < t.columns.size(); ++i) o << "---|";
  o << "\n";
  for (const auto& row : t.rows) {
    o << "|";
    for (const Cell& c : row) o << " " << mdCell(c) << " |";
    o << "\n";
  }
  return o.str();
}

Status writeTable(const Table& t, const std::string& dir) {
  const std::string csv_path = dir + "/" + t.id + ".csv";
  const std::string json_path = dir + "/" + t.id + ".json";
  std::ofstream csv(csv_path);
  csv << toCsv(t);
  std::ofstream json(json_path);
  json << toJson(t).dump(1) << "\n";
  if (!csv.good() || !json.good()) return Status(StatusCode::kIoError, "cannot write " + csv_path + " / " + json_path);
  return Status::Ok();
}

}  // namespace rtfgo::experiments
