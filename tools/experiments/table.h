// rtfgo-experiments: a results table (named columns, numeric or text cells)
// and its CSV, JSON and Markdown forms. Non-finite numbers are empty in CSV,
// null in JSON and "–" in Markdown.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "rtfgo/status.h"

namespace rtfgo::experiments {

struct Cell {
  std::string text;      // text cell (when !is_number)
  double number = 0.0;
  bool is_number = false;
  int digits = 2;        // Markdown decimals

  static Cell str(std::string s) { return Cell{std::move(s), 0.0, false, 2}; }
  static Cell num(double v, int digits = 2) { return Cell{"", v, true, digits}; }
};

struct Table {
  std::string id;                          // file stem, e.g. "accuracy"
  std::string title;                       // Markdown caption
  std::vector<std::string> columns;
  std::vector<std::vector<Cell>> rows;     // each row has columns.size() cells
};

std::string toCsv(const Table& t);
nlohmann::json toJson(const Table& t);   // {"id", "title", "columns", "rows": [{col: value}]}
std::string toMarkdown(const Table& t);

// Writes <dir>/<t.id>.csv and <dir>/<t.id>.json.
Status writeTable(const Table& t, const std::string& dir);

}  // namespace rtfgo::experiments
