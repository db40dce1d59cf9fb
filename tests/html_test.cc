// rwhe/report/html.h: the report page's parts (Base64, HtmlEscape,
// HtmlPage's section ids, the tables). The page in a browser is
// tests/scenarios/report_test.cc.
#include "rwhe/report/html.h"

#include <catch2/catch.hpp>
#include <filesystem>
#include <stdexcept>
#include <string>

#include "rwhe/output_file.h"
#include "test_util.h"

TEST_CASE("report: base64 and HTML escaping", "[report]") {
  CHECK(rwhe::Base64("") == "");
  CHECK(rwhe::Base64("f") == "Zg==");
  CHECK(rwhe::Base64("fo") == "Zm8=");
  CHECK(rwhe::Base64("foo") == "Zm9v");
  CHECK(rwhe::Base64("foobar") == "Zm9vYmFy");
  CHECK(rwhe::Base64(std::string("\xff\x00\x80", 3)) == "/wCA");
  CHECK(rwhe::HtmlEscape("lab #2: <UR5> & \"x\" 'y'") ==
        "lab #2: &lt;UR5&gt; &amp; &quot;x&quot; &#39;y&#39;");
  rwhe::HtmlPage page("t");
  CHECK_THROWS_AS(page.AddSection("a b", "A", ""), std::invalid_argument);
}

TEST_CASE("html: tables take their cells as HTML, rows their classes escaped", "[report]") {
  CHECK(rwhe::HtmlTable({"method", "<b>X</b>"}, {{"a", "1"}, {"b &amp; c", "2"}}, {"best", ""}) ==
        "<table>\n<thead><tr><th>method</th><th><b>X</b></th></tr></thead>\n<tbody>\n"
        "<tr class=\"best\"><td>a</td><td>1</td></tr>\n"
        "<tr><td>b &amp; c</td><td>2</td></tr>\n</tbody>\n</table>\n");
  CHECK_THAT(rwhe::HtmlTable({"m"}, {{"x"}}, {"a\"b"}), Catch::Contains("class=\"a&quot;b\""));
  CHECK(rwhe::KeyValueTable({{"name", "kuka_1"}}) ==
        "<table class=\"kv\">\n<tbody>\n<tr><td>name</td><td>kuka_1</td></tr>\n</tbody>\n"
        "</table>\n");
}

TEST_CASE("html: a page goes to DIR/report.html, and a file for DIR is refused naming the flag",
          "[report]") {
  namespace fs = std::filesystem;
  const fs::path dir = rwhe_test::TempDir("html_page");
  rwhe::HtmlPage page("a title");
  page.AddSection("only-1", "Only", "<p>body</p>");
  const std::string path = rwhe::WriteReportPage((dir / "new" / "folder").string(), page.Render());
  CHECK(path == (dir / "new" / "folder" / "report.html").string());
  const std::string html = rwhe_test::ReadFile(path);
  CHECK_THAT(html, Catch::Contains("<title>a title</title>"));
  CHECK_THAT(html, Catch::Contains("id=\"only-1\""));
  CHECK_THAT(html, Catch::Contains("<p>body</p>"));
  rwhe::WriteFileAtomically((dir / "a_file").string(), "x");
  CHECK_INPUT_ERROR(rwhe::WriteReportPage((dir / "a_file").string(), html, "--study-report"),
                    "--study-report", "a_file is a file: give a folder");
  fs::remove_all(dir);
}
