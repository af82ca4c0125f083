// Vega-Lite specifications for the charts of presight's reports (see html_report.h).
#pragma once

#include <string>
#include <vector>

namespace presight::eval {

struct SeriesPoint {
  std::string series;  // the line this point belongs to (a method: "D0", "presight")
  double x = 0.0;
  double y = 0.0;
};

// Lines of y over x, one colour per series; `points` draws a mark at each value as well. Non-finite y
// values (an infinite PSNR) are left out.
std::string LineChartSpec(const std::string& title, const std::string& x_title, const std::string& y_title,
                          const std::vector<SeriesPoint>& data, bool points = false);

// A histogram of `values` with bins of `bin_step` (> 0).
std::string HistogramSpec(const std::string& title, const std::string& x_title, const std::vector<double>& values,
                          double bin_step);

}  // namespace presight::eval
