#include "rwhe/report/html.h"

#include <filesystem>
#include <stdexcept>

#include "rwhe/dataset.h"  // InputError
#include "rwhe/output_file.h"

namespace rwhe {

std::string HtmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string Base64(const std::string& bytes) {
  static const char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 |
                       static_cast<unsigned char>(bytes[i + 1]) << 8 |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += kAlphabet[v >> 6 & 63];
    out += kAlphabet[v & 63];
  }
  if (i < bytes.size()) {
    const bool two = i + 1 < bytes.size();
    const unsigned v = static_cast<unsigned char>(bytes[i]) << 16 |
                       (two ? static_cast<unsigned char>(bytes[i + 1]) << 8 : 0);
    out += kAlphabet[v >> 18 & 63];
    out += kAlphabet[v >> 12 & 63];
    out += two ? kAlphabet[v >> 6 & 63] : '=';
    out += '=';
  }
  return out;
}

std::string InlineImage(const std::string& encoded, const std::string& alt, int width_css) {
  const bool jpeg = encoded.size() > 2 && static_cast<unsigned char>(encoded[0]) == 0xff &&
                    static_cast<unsigned char>(encoded[1]) == 0xd8;
  std::string tag = "<img alt=\"" + HtmlEscape(alt) + "\" title=\"" + HtmlEscape(alt) + "\"";
  if (width_css > 0) tag += " style=\"width:" + std::to_string(width_css) + "px\"";
  return tag + " src=\"data:image/" + (jpeg ? "jpeg" : "png") + ";base64," + Base64(encoded) +
         "\">";
}

std::string HtmlTable(const std::vector<std::string>& header,
                      const std::vector<std::vector<std::string>>& rows,
                      const std::vector<std::string>& row_classes) {
  std::string t = "<table>\n<thead><tr>";
  for (const std::string& h : header) t += "<th>" + h + "</th>";
  t += "</tr></thead>\n<tbody>\n";
  for (size_t r = 0; r < rows.size(); ++r) {
    const std::string cls = r < row_classes.size() ? row_classes[r] : "";
    t += cls.empty() ? "<tr>" : "<tr class=\"" + HtmlEscape(cls) + "\">";
    for (const std::string& c : rows[r]) t += "<td>" + c + "</td>";
    t += "</tr>\n";
  }
  return t + "</tbody>\n</table>\n";
}

std::string KeyValueTable(const std::vector<std::vector<std::string>>& rows) {
  std::string t = "<table class=\"kv\">\n<tbody>\n";
  for (const std::vector<std::string>& row : rows) {
    t += "<tr>";
    for (const std::string& c : row) t += "<td>" + c + "</td>";
    t += "</tr>\n";
  }
  return t + "</tbody>\n</table>\n";
}

std::string WriteReportPage(const std::string& dir, const std::string& html,
                            const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    throw InputError(flag + " " + dir + " is a file: give a folder (report.html goes in it)");
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(flag + " " + dir + ": cannot create the folder: " + ec.message());
  const std::string path = (fs::path(dir) / "report.html").string();
  WriteFileAtomically(path, html);
  return path;
}

HtmlPage::HtmlPage(std::string title) : title_(std::move(title)) {}

void HtmlPage::AddSection(const std::string& id, const std::string& heading,
                          const std::string& body_html) {
  if (id.empty() ||
      id.find_first_not_of("abcdefghijklmnopqrstuvwxyz"
                           "ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-") != std::string::npos) {
    throw std::invalid_argument("HtmlPage: section id '" + id + "' is not letters, digits, '-'");
  }
  sections_.push_back({id, heading, body_html});
}

namespace {

// Plain CSS, no external fonts or scripts: the page must open offline.
const char kStyle[] = R"css(
body { font-family: sans-serif; margin: 1.5em auto; max-width: 1200px; padding: 0 1em;
       color: #222; background: #fff; line-height: 1.35; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.25em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
.subtitle { color: #555; margin-top: 0; }
nav { background: #f4f4f4; padding: 0.5em 0.8em; border-radius: 4px; }
nav a { margin-right: 1.1em; }
table { border-collapse: collapse; font-size: 0.9em; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; white-space: nowrap; }
th { background: #eee; white-space: normal; vertical-align: bottom; }
td:first-child, th:first-child { text-align: left; }
table.kv td { text-align: left; }
table.kv td:first-child { background: #f4f4f4; }
tr.best { background: #e5f3e5; font-weight: bold; }
tr.failed { color: #a00; }
tr.skipped { color: #888; }
div.scroll { overflow-x: auto; }
pre { background: #f7f7f7; padding: 0.5em; overflow-x: auto; font-size: 0.88em; }
.warning { color: #8a4b00; }
p.verdict { font-size: 1.15em; padding: 0.4em 0.6em; border-radius: 4px; }
p.grade-good { background: #e5f3e5; }
p.grade-usable { background: #fff4d6; }
p.grade-poor { background: #fbe3e3; }
.views { display: flex; flex-wrap: wrap; gap: 12px; }
figure { margin: 0; }
figcaption { font-size: 0.85em; color: #444; max-width: 580px; }
img { max-width: 100%; height: auto; }
.legend span { display: inline-block; margin-right: 1.2em; }
.swatch { display: inline-block; width: 1.4em; height: 0.7em; vertical-align: middle;
          margin-right: 0.3em; }
)css";

// Runs once the page (with its inline images) has loaded.
const char kCheck[] = R"js(
window.addEventListener('load', function () {
  var images = document.images, bad = [];
  for (var i = 0; i < images.length; ++i) {
    if (!images[i].complete || images[i].naturalWidth === 0) bad.push(images[i].alt);
  }
  var sections = document.querySelectorAll('section[id]'), ids = [];
  for (var k = 0; k < sections.length; ++k) ids.push(sections[k].id);
  document.body.setAttribute('data-images', (images.length - bad.length) + '/' + images.length);
  document.body.setAttribute('data-sections', ids.join(' '));
  // Where the page's key elements end (px from the top) and whether a wide
  // table overflows its box: what a reader sees on the first screen.
  var keys = document.querySelectorAll('[data-key]'), at = [];
  for (var j = 0; j < keys.length; ++j) {
    at.push(keys[j].getAttribute('data-key') + ':' +
            Math.round(keys[j].getBoundingClientRect().bottom + window.scrollY));
  }
  document.body.setAttribute('data-key-bottoms', at.join(' '));
  var fits = document.querySelectorAll('[data-fit]'), wide = [];
  for (var f = 0; f < fits.length; ++f) {
    if (fits[f].scrollWidth > fits[f].clientWidth + 1) wide.push(fits[f].getAttribute('data-fit'));
  }
  document.body.setAttribute('data-overflow', wide.join(' '));
  if (bad.length) console.error('report: ' + bad.length + ' image(s) did not decode: ' + bad.join(', '));
});
)js";

}  // namespace

std::string HtmlPage::Render() const {
  std::string h = "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  h += "<meta name=\"generator\" content=\"rwhe\">\n";
  h += "<title>" + HtmlEscape(title_) + "</title>\n<style>" + kStyle + "</style>\n";
  h += "<script>" + std::string(kCheck) + "</script>\n</head>\n<body>\n";
  h += "<h1>" + HtmlEscape(title_) + "</h1>\n";
  if (!subtitle_.empty()) h += "<p class=\"subtitle\">" + subtitle_ + "</p>\n";
  h += "<nav>";
  for (const Section& s : sections_) {
    h += "<a href=\"#" + s.id + "\">" + HtmlEscape(s.heading) + "</a>";
  }
  h += "</nav>\n";
  for (const Section& s : sections_) {
    h += "<section id=\"" + s.id + "\">\n<h2>" + HtmlEscape(s.heading) + "</h2>\n" + s.body +
         "\n</section>\n";
  }
  return h + "</body>\n</html>\n";
}

}  // namespace rwhe
