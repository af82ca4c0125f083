#include "presight/eval/html_report.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "presight/eval/charts.h"
#include "presight/testing/testing.h"
#include "presight/util/file.h"

namespace presight::eval {
namespace {

TEST(HtmlReportTest, EscapesTextAndWritesBlocksInOrder) {
  HtmlReport report("a <b> & c");
  report.AddHeading("Quality");
  report.AddParagraph("PSNR > 30 dB");
  report.AddTable({"method", "psnr_db"}, {{"D0", "15.2"}, {"presight", "31.0"}});
  report.AddImages({{"frames/d0.png", "D0 \"delayed\""}});
  const std::string html = report.Html();
  EXPECT_NE(html.find("<title>a &lt;b&gt; &amp; c</title>"), std::string::npos);
  EXPECT_NE(html.find("<p>PSNR &gt; 30 dB</p>"), std::string::npos);
  EXPECT_NE(html.find("<td>presight</td><td>31.0</td>"), std::string::npos);
  EXPECT_NE(html.find("<img src=\"frames/d0.png\" alt=\"D0 &quot;delayed&quot;\">"), std::string::npos);
  EXPECT_LT(html.find("<h2>Quality</h2>"), html.find("<table>"));
}

TEST(HtmlReportTest, ChartsAreEmbeddedAsValidJsonThatCannotCloseTheScript) {
  HtmlReport report("charts");
  ASSERT_TRUE(report
                  .AddChart(LineChartSpec("</script> title", "t [s]", "PSNR [dB]",
                                          {{"D0", 0.0, 15.0}, {"D0", 1.0, INFINITY}, {"presight", 0.0, 30.0}}))
                  .ok());
  EXPECT_FALSE(report.AddChart("[1, 2]").ok());
  EXPECT_FALSE(report.AddChart("{not json").ok());
  const std::string html = report.Html();
  EXPECT_EQ(html.find("</script> title"), std::string::npos);
  EXPECT_NE(html.find("<\\/script> title"), std::string::npos);
  EXPECT_NE(html.find("vegaEmbed('#chart1'"), std::string::npos);
  EXPECT_EQ(html.find("#chart2"), std::string::npos);
}

TEST(ChartsTest, LineChartLeavesOutNonFiniteValues) {
  const nlohmann::json spec =
      nlohmann::json::parse(LineChartSpec("t", "x", "y", {{"a", 0, 1}, {"a", 1, NAN}, {"b", 2, 3}}, true));
  ASSERT_EQ(spec["data"]["values"].size(), 2u);
  EXPECT_EQ(spec["data"]["values"][1]["series"], "b");
  EXPECT_EQ(spec["mark"]["point"], true);
  EXPECT_EQ(spec["encoding"]["color"]["field"], "series");
}

TEST(ChartsTest, HistogramBinsAtTheGivenStep) {
  const nlohmann::json spec = nlohmann::json::parse(HistogramSpec("frame time", "ms", {1.0, 2.0, 2.5}, 0.5));
  EXPECT_EQ(spec["data"]["values"].size(), 3u);
  EXPECT_EQ(spec["encoding"]["x"]["bin"]["step"], 0.5);
  EXPECT_EQ(spec["encoding"]["y"]["aggregate"], "count");
}

TEST(HtmlReportTest, WriteCopiesTheChartingScriptsBesideThePage) {
  // A stand-in script folder through PRESIGHT_WEB_DIR, so that the test does not depend on npm.
  const std::filesystem::path temp = testing::TempDir();
  const std::filesystem::path web = temp / "web";
  for (const char* script :
       {"vega/build/vega.min.js", "vega-lite/build/vega-lite.min.js", "vega-embed/build/vega-embed.min.js"}) {
    std::filesystem::create_directories((web / script).parent_path());
    ASSERT_TRUE(WriteFileAtomically((web / script).string(), std::string("// ") + script + "\n").ok());
  }
  ASSERT_EQ(::setenv("PRESIGHT_WEB_DIR", web.c_str(), 1), 0);
  auto found = FindChartScripts();
  ASSERT_TRUE(found.ok()) << found.error().message();
  ASSERT_EQ(*found, web);
  const std::filesystem::path out = temp / "report";
  HtmlReport report("written");
  report.AddParagraph("hello");
  const Status written = report.Write(out);
  ::unsetenv("PRESIGHT_WEB_DIR");
  ASSERT_TRUE(written.ok()) << written.error().message();
  auto html = ReadFileText((out / "report.html").string());
  ASSERT_TRUE(html.ok());
  EXPECT_NE(html->find("<p>hello</p>"), std::string::npos);
  auto vega_lite = ReadFileText((out / "vendor" / "vega-lite.min.js").string());
  ASSERT_TRUE(vega_lite.ok());
  EXPECT_EQ(*vega_lite, "// vega-lite/build/vega-lite.min.js\n");
}

TEST(HtmlReportTest, WriteNamesAnUnwritableFolder) {
  HtmlReport report("x");
  const Status written = report.Write("/proc/presight-cannot-write");
  ASSERT_FALSE(written.ok());
  EXPECT_EQ(written.error().code(), ErrorCode::kIo);
  EXPECT_NE(written.error().message().find("/proc/presight-cannot-write"), std::string::npos);
}

}  // namespace
}  // namespace presight::eval
