#pragma once
// A report as plain blocks (headings, paragraphs, tables, images), written once and rendered both as
// Markdown and as self-contained HTML (images next to it), so the two never drift apart.
#include <string>
#include <vector>

namespace sphx::cli {

class Report {
 public:
  explicit Report(std::string title) : m_title(std::move(title)) {}
  void heading(std::string text, int level = 2);
  void paragraph(std::string text);
  void table(std::vector<std::string> head, std::vector<std::vector<std::string>> rows);
  void image(std::string file, std::string alt);

  std::string markdown() const;
  std::string html() const;

 private:
  struct Block {
    enum class Kind { Heading, Paragraph, Table, Image } kind;
    int level = 2;
    std::string text;  // heading or paragraph text, image alt
    std::string file;  // image
    std::vector<std::string> head;
    std::vector<std::vector<std::string>> rows;
  };
  std::string m_title;
  std::vector<Block> m_blocks;
};

}  // namespace sphx::cli
