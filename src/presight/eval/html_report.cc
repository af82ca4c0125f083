#include "presight/eval/html_report.h"

#include <unistd.h>

#include <cstdlib>
#include <nlohmann/json.hpp>
#include <system_error>

#include "presight/util/file.h"

#ifndef PRESIGHT_WEB_MODULES_DIR
#define PRESIGHT_WEB_MODULES_DIR ""
#endif

namespace presight::eval {
namespace {

constexpr const char* kScripts[] = {"vega/build/vega.min.js", "vega-lite/build/vega-lite.min.js",
                                    "vega-embed/build/vega-embed.min.js"};

bool HasScripts(const std::filesystem::path& dir) {
  std::error_code error;
  for (const char* script : kScripts) {
    if (!std::filesystem::is_regular_file(dir / script, error)) return false;
  }
  return true;
}

std::filesystem::path ExecutableDir() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path() : exe.parent_path();
}

}  // namespace

std::string EscapeHtml(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

Result<std::filesystem::path> FindChartScripts() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("PRESIGHT_WEB_DIR"); env != nullptr && *env != '\0') candidates.emplace_back(env);
  if (*PRESIGHT_WEB_MODULES_DIR != '\0') candidates.emplace_back(PRESIGHT_WEB_MODULES_DIR);
  if (const std::filesystem::path exe_dir = ExecutableDir(); !exe_dir.empty()) {
    candidates.push_back(exe_dir.parent_path() / "share" / "presight" / "web");
  }
  std::string searched;
  for (const std::filesystem::path& dir : candidates) {
    if (HasScripts(dir)) return dir;
    searched += (searched.empty() ? "" : ", ") + dir.string();
  }
  return Error(ErrorCode::kNotFound, "the charting scripts (vega, vega-lite, vega-embed) are not in " +
                                         (searched.empty() ? std::string("any known place") : searched) +
                                         "; run scripts/setup.sh (npm ci in web/) or set PRESIGHT_WEB_DIR");
}

HtmlReport::HtmlReport(std::string title) : title_(std::move(title)) {}

void HtmlReport::AddHeading(const std::string& text, int level) {
  level = std::clamp(level, 1, 4);
  blocks_.push_back("<h" + std::to_string(level) + ">" + EscapeHtml(text) + "</h" + std::to_string(level) + ">");
}

void HtmlReport::AddParagraph(const std::string& text) {
  blocks_.push_back("<p>" + EscapeHtml(text) + "</p>");
}

void HtmlReport::AddTable(const std::vector<std::string>& header, const std::vector<std::vector<std::string>>& rows) {
  std::string html = "<table>\n<tr>";
  for (const std::string& h : header) html += "<th>" + EscapeHtml(h) + "</th>";
  html += "</tr>\n";
  for (const auto& row : rows) {
    html += "<tr>";
    for (const std::string& cell : row) html += "<td>" + EscapeHtml(cell) + "</td>";
    html += "</tr>\n";
  }
  blocks_.push_back(html + "</table>");
}

void HtmlReport::AddImages(const std::vector<ReportImage>& images) {
  std::string html = "<div class=\"images\">";
  for (const ReportImage& image : images) {
    html += "<figure><a href=\"" + EscapeHtml(image.file) + "\"><img src=\"" + EscapeHtml(image.file) + "\" alt=\"" +
            EscapeHtml(image.caption) + "\"></a><figcaption>" + EscapeHtml(image.caption) + "</figcaption></figure>";
  }
  blocks_.push_back(html + "</div>");
}

Status HtmlReport::AddChart(const std::string& vega_lite_json) {
  nlohmann::json spec = nlohmann::json::parse(vega_lite_json, nullptr, /*allow_exceptions=*/false);
  if (spec.is_discarded() || !spec.is_object()) {
    return Error(ErrorCode::kInvalidArgument, "report chart: the Vega-Lite specification is not a JSON object");
  }
  const std::string id = "chart" + std::to_string(++charts_);
  // The JSON goes inside a <script> element: "</" must not end it early.
  std::string json = spec.dump();
  for (std::size_t at = json.find("</"); at != std::string::npos; at = json.find("</", at + 3))
    json.insert(at + 1, "\\");
  blocks_.push_back("<div class=\"chart\" id=\"" + id + "\"><p class=\"note\">Chart " + id +
                    " needs the scripts in vendor/.</p></div>\n<script>if (window.vegaEmbed) { vegaEmbed('#" + id +
                    "', " + json + ", {actions: false}); }</script>");
  return OkStatus();
}

std::string HtmlReport::Html() const {
  std::string html =
      "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>" + EscapeHtml(title_) +
      "</title>\n<style>\nbody { font-family: sans-serif; margin: 1.5em; max-width: 1400px; color: #222; }\n"
      "table { border-collapse: collapse; margin: 0.5em 0 1em; }\n"
      "td, th { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }\n"
      "th { background: #eee; }\n.images { display: flex; flex-wrap: wrap; gap: 0.6em; }\n"
      "figure { margin: 0; } figure img { max-width: 330px; border: 1px solid #999; display: block; }\n"
      "figcaption { font-size: 0.85em; text-align: center; }\n.chart { margin: 0.5em 0 1.2em; }\n"
      ".note { color: #a33; }\n</style>\n"
      "<script src=\"vendor/vega.min.js\"></script>\n<script src=\"vendor/vega-lite.min.js\"></script>\n"
      "<script src=\"vendor/vega-embed.min.js\"></script>\n</head><body>\n<h1>" +
      EscapeHtml(title_) + "</h1>\n";
  for (const std::string& block : blocks_) html += block + "\n";
  return html + "</body></html>\n";
}

Status HtmlReport::Write(const std::filesystem::path& dir, const std::string& file_name) const {
  std::error_code error;
  std::filesystem::create_directories(dir / "vendor", error);
  if (error) return Error(ErrorCode::kIo, "cannot create '" + (dir / "vendor").string() + "': " + error.message());
  PRESIGHT_TRY(WriteFileAtomically((dir / file_name).string(), Html()));
  Result<std::filesystem::path> scripts = FindChartScripts();
  if (!scripts.ok()) return scripts.error();
  for (const char* script : kScripts) {
    const std::filesystem::path source = *scripts / script;
    std::filesystem::copy_file(source, dir / "vendor" / source.filename(),
                               std::filesystem::copy_options::overwrite_existing, error);
    if (error)
      return Error(ErrorCode::kIo, "cannot copy '" + source.string() + "' into the report: " + error.message());
  }
  return OkStatus();
}

}  // namespace presight::eval
