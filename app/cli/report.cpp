#include "report.hpp"

#include <sstream>

namespace sphx::cli {

namespace {

std::string escape(const std::string& s) {
  std::string o;
  for (const char c : s) {
    if (c == '<') o += "&lt;";
    else if (c == '>') o += "&gt;";
    else if (c == '&') o += "&amp;";
    else if (c == '"') o += "&quot;";
    else o += c;
  }
  return o;
}

std::string mdCell(const std::string& s) {
  std::string o;
  for (const char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

}  // namespace

void Report::heading(std::string text, int level) { m_blocks.push_back({Block::Kind::Heading, level, std::move(text), {}, {}, {}}); }
void Report::paragraph(std::string text) { m_blocks.push_back({Block::Kind::Paragraph, 0, std::move(text), {}, {}, {}}); }
void Report::table(std::vector<std::string> head, std::vector<std::vector<std::string>> rows) {
  m_blocks.push_back({Block::Kind::Table, 0, {}, {}, std::move(head), std::move(rows)});
}
void Report::image(std::string file, std::string alt) {
  m_blocks.push_back({Block::Kind::Image, 0, std::move(alt), std::move(file), {}, {}});
}

std::string Report::markdown() const {
  std::ostringstream md;
  md << "# " << m_title << "\n\n";
  for (const Block& b : m_blocks) {
    switch (b.kind) {
      case Block::Kind::Heading: md << std::string(static_cast<std::size_t>(b.level), '#') << ' ' << b.text << "\n\n"; break;
      case Block::Kind::Paragraph: md << b.text << "\n\n"; break;
      case Block::Kind::Image: md << "![" << b.text << "](" << b.file << ")\n\n"; break;
      case Block::Kind::Table:
        md << '|';
        for (const auto& h : b.head) md << ' ' << mdCell(h) << " |";
        md << "\n|";
        for (std::size_t i = 0; i < b.head.size(); ++i) md << " --- |";
        md << '\n';
        for (const auto& row : b.rows) {
          md << '|';
          for (const auto& c : row) md << ' ' << mdCell(c) << " |";
          md << '\n';
        }
        md << '\n';
        break;
    }
  }
  return md.str();
}

std::string Report::html() const {
  std::ostringstream h;
  h << "<!doctype html><html><head><meta charset=\"utf-8\"><title>" << escape(m_title) << "</title><style>"
       "body{font-family:DejaVu Sans,sans-serif;max-width:1250px;margin:2em auto;color:#222}"
       "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:4px 8px;vertical-align:top}"
       "th{background:#eee}img{max-width:100%}</style></head><body>\n<h1>"
    << escape(m_title) << "</h1>\n";
  for (const Block& b : m_blocks) {
    switch (b.kind) {
      case Block::Kind::Heading: h << "<h" << b.level << '>' << escape(b.text) << "</h" << b.level << ">\n"; break;
      case Block::Kind::Paragraph: h << "<p>" << escape(b.text) << "</p>\n"; break;
      case Block::Kind::Image: h << "<img src=\"" << escape(b.file) << "\" alt=\"" << escape(b.text) << "\">\n"; break;
      case Block::Kind::Table:
        h << "<table><tr>";
        for (const auto& c : b.head) h << "<th>" << escape(c) << "</th>";
        h << "</tr>\n";
        for (const auto& row : b.rows) {
          h << "<tr>";
          for (const auto& c : row) h << "<td>" << escape(c) << "</td>";
          h << "</tr>\n";
        }
        h << "</table>\n";
        break;
    }
  }
  h << "</body></html>\n";
  return h.str();
}

}  // namespace sphx::cli
