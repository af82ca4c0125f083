#include "presight/eval/charts.h"

#include <cmath>
#include <nlohmann/json.hpp>

namespace presight::eval {

std::string LineChartSpec(const std::string& title, const std::string& x_title, const std::string& y_title,
                          const std::vector<SeriesPoint>& data, bool points) {
  nlohmann::json values = nlohmann::json::array();
  for (const SeriesPoint& p : data) {
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) continue;
    values.push_back({{"series", p.series}, {"x", p.x}, {"y", p.y}});
  }
  nlohmann::json mark = {{"type", "line"}, {"point", points}};
  nlohmann::json spec = {
      {"$schema", "https://vega.github.io/schema/vega-lite/v5.json"},
      {"title", title},
      {"width", 560},
      {"height", 260},
      {"data", {{"values", values}}},
      {"mark", mark},
      {"encoding",
       {{"x", {{"field", "x"}, {"type", "quantitative"}, {"title", x_title}}},
        {"y", {{"field", "y"}, {"type", "quantitative"}, {"title", y_title}, {"scale", {{"zero", false}}}}},
        {"color", {{"field", "series"}, {"type", "nominal"}, {"title", "method"}}},
        {"tooltip", {{{"field", "series"}}, {{"field", "x"}}, {{"field", "y"}}}}}},
  };
  return spec.dump();
}

std::string HistogramSpec(const std::string& title, const std::string& x_title, const std::vector<double>& values,
                          double bin_step) {
  nlohmann::json data = nlohmann::json::array();
  for (double v : values) {
    if (std::isfinite(v)) data.push_back({{"v", v}});
  }
  nlohmann::json spec = {
      {"$schema", "https://vega.github.io/schema/vega-lite/v5.json"},
      {"title", title},
      {"width", 560},
      {"height", 220},
      {"data", {{"values", data}}},
      {"mark", "bar"},
      {"encoding",
       {{"x", {{"field", "v"}, {"bin", {{"step", bin_step > 0.0 ? bin_step : 1.0}}}, {"title", x_title}}},
        {"y", {{"aggregate", "count"}, {"title", "frames"}}}}},
  };
  return spec.dump();
}

}  // namespace presight::eval
