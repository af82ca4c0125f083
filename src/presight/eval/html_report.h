// HtmlReport: a self-contained HTML page of results, with charts that open offline.
//
// A report is a sequence of blocks (headings, paragraphs, tables, rows of images, charts) written to
// DIR/<name>.html. Charts are Vega-Lite specifications (JSON text) drawn in the browser by Vega-Lite
// (the pinned packages of web/package.json); Write copies the three scripts (vega, vega-lite,
// vega-embed) into DIR/vendor/, so that the page needs no network. Images are files in DIR referred to
// by relative paths; the report does not write them.
//
// The scripts are looked up in $PRESIGHT_WEB_DIR, then in the source tree's web/node_modules (set at
// build time), then in share/presight/web beside the installed executable.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "presight/util/status.h"

namespace presight::eval {

struct ReportImage {
  std::string file;     // relative to the report's folder
  std::string caption;  // plain text
};

class HtmlReport {
 public:
  explicit HtmlReport(std::string title);

  // Text arguments are plain text (escaped when written).
  void AddHeading(const std::string& text, int level = 2);
  void AddParagraph(const std::string& text);
  void AddTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows);
  void AddImages(const std::vector<ReportImage>& images);
  // A Vega-Lite specification as JSON text. Errors (kInvalidArgument) when it is not a JSON object.
  Status AddChart(const std::string& vega_lite_json);

  // The page's HTML.
  std::string Html() const;
  // Writes DIR/file_name and DIR/vendor/*.js. kIo when DIR cannot be written; kNotFound when the
  // charting scripts are missing (the page is written all the same, with a note in place of each chart).
  Status Write(const std::filesystem::path& dir, const std::string& file_name = "report.html") const;

 private:
  std::string title_;
  std::vector<std::string> blocks_;
  int charts_ = 0;
};

// The folder holding vega/build/vega.min.js, vega-lite/build/vega-lite.min.js and
// vega-embed/build/vega-embed.min.js, or kNotFound naming the places searched.
Result<std::filesystem::path> FindChartScripts();

// Escapes &, <, >, " and ' for HTML text and attributes.
std::string EscapeHtml(const std::string& text);

}  // namespace presight::eval
