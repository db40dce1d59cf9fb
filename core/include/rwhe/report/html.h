// A self-contained HTML page: sections with their own ids, a table of
// contents, one style sheet, and every image inline as a data: URI, so that
// the page is one file that opens anywhere (a browser, a CI artifact, mail).
//
//   rwhe::HtmlPage page("kuka_1: calibration report");
//   page.AddSection("methods", "Methods", "<table>...</table>");
//   rwhe::WriteFileAtomically(dir + "/report.html", page.Render());
//
// The page checks itself when it has loaded: <body> gets data-images="N/M"
// (images that decoded / all) and data-sections="id id ..." (the sections
// present), and an image that did not decode is reported with console.error.
// Otherwise the page writes nothing to the console, so that a browser test
// can take any console message as a failure (tests/scenarios/report_test.cc).
#pragma once

#include <string>
#include <vector>

namespace rwhe {

// &, <, >, " and ' as entities.
std::string HtmlEscape(const std::string& text);

// RFC 4648 base64 of `bytes` (with padding).
std::string Base64(const std::string& bytes);

// <img> of an encoded image (PNG or JPEG, by its magic bytes) as a data: URI;
// `alt` and `title` escaped. width_css > 0 sets the displayed width (CSS px).
std::string InlineImage(const std::string& encoded, const std::string& alt, int width_css = 0);

// <table> from a header row and body rows of cells that are HTML already
// (escape text with HtmlEscape). `row_classes`, when not empty, gives each
// body row a class ("" for none).
std::string HtmlTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows,
                      const std::vector<std::string>& row_classes = {});

// Writes `html` to DIR/report.html (DIR created when missing; a file there
// is refused) and returns that path. `flag` names the option in errors.
std::string WriteReportPage(const std::string& dir, const std::string& html,
                            const std::string& flag = "--report");

// A two-column table of names and values (HTML) without a header row, the
// values left-aligned.
std::string KeyValueTable(const std::vector<std::vector<std::string>>& rows);

class HtmlPage {
 public:
  explicit HtmlPage(std::string title);
  // A line under the title (HTML).
  void SetSubtitle(const std::string& html) { subtitle_ = html; }
  // `id`: letters, digits and '-' only (throws std::invalid_argument).
  void AddSection(const std::string& id, const std::string& heading, const std::string& body_html);
  std::string Render() const;

 private:
  struct Section {
    std::string id, heading, body;
  };
  std::string title_, subtitle_;
  std::vector<Section> sections_;
};

}  // namespace rwhe
