#include "analysis/csv_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "analysis/load_responses.h"
#include "analysis_test_util.h"

namespace percal::analysis {
namespace {

namespace fs = std::filesystem;

fs::path Write(const std::string& dir, const std::string& text) {
  const fs::path path = FreshTestDir("csv_table_" + dir) / "table.csv";
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

std::vector<std::vector<std::string>> ReadAll(const fs::path& path, size_t buffer_bytes = CsvReader::kDefaultBufferBytes) {
  CsvReader csv(path.string(), buffer_bytes);
  std::vector<std::vector<std::string>> rows{csv.header()};
  while (csv.Next()) rows.emplace_back(csv.fields().begin(), csv.fields().end());
  EXPECT_EQ(csv.offset(), csv.file_bytes()) << "buffer " << buffer_bytes;
  return rows;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsvReader, ColumnsByNameAndNumbers) {
  const fs::path path = Write("numbers", "id,ms,x\na,1200,-1.5e-3\nbb,,0.1\n");
  CsvReader csv(path.string());
  EXPECT_EQ(csv.Column("ms"), 1);
  EXPECT_EQ(csv.Column("x"), 2);
  EXPECT_EQ(csv.Column("missing"), -1);
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.row(), 1u);
  EXPECT_EQ(csv.Field(0), "a");
  EXPECT_EQ(csv.Number(1), 1200);
  EXPECT_EQ(csv.Number(2), -1.5e-3);
  ASSERT_TRUE(csv.Next());
  EXPECT_TRUE(std::isnan(csv.Number(1)));
  EXPECT_EQ(csv.Number(2), 0.1);  // correctly rounded, as strtod
  EXPECT_FALSE(csv.Next());
}

TEST(CsvReader, QuotesCrLfBlankLinesAndNoFinalNewline) {
  const fs::path path = Write("quotes",
                              "a,b,c\r\n"
                              "\"x, y\",\"say \"\"hi\"\"\",\"two\nlines\"\r\n"
                              "\r\n"
                              "\n"
                              ",,\n"
                              "a field longer than sixteen bytes,b,the last one without a newline");
  const auto rows = ReadAll(path);
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0], (std::vector<std::string>{"a", "b", "c"}));
  EXPECT_EQ(rows[1], (std::vector<std::string>{"x, y", "say \"hi\"", "two\nlines"}));
  EXPECT_EQ(rows[2], (std::vector<std::string>{"", "", ""}));
  EXPECT_EQ(rows[3], (std::vector<std::string>{"a field longer than sixteen bytes", "b", "the last one without a newline"}));
}

// The file is read in blocks: with every buffer size from 1 byte up, some record, quoted
// field, doubled quote, CRLF or lone CR lies across the end of the bytes read so far, and
// records longer than the buffer grow it. Each size must read what the default one reads.
TEST(CsvReader, RecordsAcrossBufferRefills) {
  const std::string text =
      "a,b,c\r\n"
      "\"x, y\",\"say \"\"hi\"\"\",\"two\nlines\"\r\n"
      "\r\n"
      "\n"
      ",,\n"
      "lone,cr,ends it\r"
      "1,2,\"\"\n"
      "a field longer than sixteen bytes,b,the last one without a newline";
  const fs::path path = Write("refills", text);
  const auto expected = ReadAll(path);
  ASSERT_EQ(expected.size(), 6u);
  EXPECT_EQ(expected[3], (std::vector<std::string>{"lone", "cr", "ends it"}));
  EXPECT_EQ(expected[4], (std::vector<std::string>{"1", "2", ""}));
  for (size_t bytes = 1; bytes <= text.size() + 1; ++bytes) EXPECT_EQ(ReadAll(path, bytes), expected) << "buffer " << bytes;
  // Errors name the same row whatever the buffer.
  // (A CRLF read as CR, then LF, would count a blank line and shift the row number.)
  const fs::path quote = Write("refills_quote", "a,b\r\n\"1\",2\r\n3,\"4\r\n");
  const fs::path count = Write("refills_count", "a,b\r\n\"1\",2\r\n3,4\r\n5,6,7\r\n");
  for (size_t bytes = 1; bytes <= 24; ++bytes) {
    EXPECT_NE(ErrorOf([&] { ReadAll(quote, bytes); }).find("row 2: unterminated quoted field"), std::string::npos) << bytes;
    EXPECT_NE(ErrorOf([&] { ReadAll(count, bytes); }).find("row 3 has 3 fields"), std::string::npos) << bytes;
  }
}

TEST(CsvReader, PeekNextFieldGuessesOrGivesUp) {
  CsvReader csv(Write("peek", "id,name\n1,a\n2,bb\n\"3\",c\n4,d").string());
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.PeekNextField(0), "2");
  EXPECT_EQ(csv.PeekNextField(1), "bb");
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.PeekNextField(0), "");  // a quote: no guess
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.Field(0), "3");
  EXPECT_EQ(csv.PeekNextField(0), "4");
  EXPECT_EQ(csv.PeekNextField(1), "");  // runs to the end of the bytes read
  EXPECT_EQ(csv.PeekNextField(5), "");  // no such field
  ASSERT_TRUE(csv.Next());
  EXPECT_EQ(csv.PeekNextField(0), "");
  EXPECT_FALSE(csv.Next());
}

// Random tables with commas, quotes, line breaks and long fields, written by an independent
// RFC 4180 writer, read back field for field.
TEST(CsvReader, RoundTripsRandomTables) {
  std::mt19937 rng(7);
  const std::string alphabet = "abc,\"\n\r 0123456789.-e";
  for (int trial = 0; trial < 20; ++trial) {
    const int columns = 1 + static_cast<int>(rng() % 30);
    std::vector<std::vector<std::string>> table;
    for (int r = 0; r < 50; ++r) {
      std::vector<std::string> row;
      for (int c = 0; c < columns; ++c) {
        std::string f;
        const int n = static_cast<int>(rng() % (rng() % 4 == 0 ? 40 : 8));
        for (int k = 0; k < n; ++k) f += rng() % 3 ? alphabet[rng() % 3] : alphabet[rng() % alphabet.size()];
        row.push_back(f);
      }
      // A one-field empty record would read as a blank line, which the reader skips.
      if (columns == 1 && row[0].empty()) row[0] = "z";
      table.push_back(row);
    }
    std::string text;
    for (const auto& row : table) {
      for (size_t c = 0; c < row.size(); ++c) {
        const std::string& f = row[c];
        if (c) text += ',';
        if (f.find_first_of(",\"\n\r") == std::string::npos) {
          text += f;
        } else {
          text += '"';
          for (const char ch : f) text += ch == '"' ? std::string("\"\"") : std::string(1, ch);
          text += '"';
        }
      }
      text += trial % 2 ? "\r\n" : "\n";
    }
    const fs::path path = Write("random", text);
    EXPECT_EQ(ReadAll(path), table) << "trial " << trial;
    for (const size_t bytes : {7, 64, 1000}) EXPECT_EQ(ReadAll(path, bytes), table) << "trial " << trial << ", buffer " << bytes;
  }
}

TEST(CsvReader, BadInputNamesFileRowAndColumn) {
  EXPECT_NE(ErrorOf([] { CsvReader csv("/nonexistent/table.csv"); }).find("cannot open"), std::string::npos);
  EXPECT_NE(ErrorOf([] { CsvReader csv(Write("empty", "").string()); }).find("empty file"), std::string::npos);
  const fs::path count = Write("count", "a,b\n1,2\n1,2,3\n");
  EXPECT_NE(ErrorOf([&] { ReadAll(count); }).find("row 2 has 3 fields, the header 2"), std::string::npos);
  const fs::path quote = Write("quote", "a,b\n1,\"2\n");
  EXPECT_NE(ErrorOf([&] { ReadAll(quote); }).find("row 1: unterminated quoted field"), std::string::npos);
  const fs::path after = Write("after", "a,b\n1,\"2\"x\n");
  EXPECT_NE(ErrorOf([&] { ReadAll(after); }).find("row 1: text after a closing quote"), std::string::npos);
  const fs::path number = Write("number", "a,ms\n1,12x\n");
  const std::string why = ErrorOf([&] {
    CsvReader csv(number.string());
    while (csv.Next()) csv.Number(1);
  });
  EXPECT_NE(why.find("row 1, column ms: not a number (got '12x')"), std::string::npos) << why;
  EXPECT_NE(why.find(number.string()), std::string::npos) << why;
}

TEST(ParseDouble, WholeFieldOnly) {
  double x = 0;
  EXPECT_TRUE(ParseDouble("3.25", &x));
  EXPECT_EQ(x, 3.25);
  EXPECT_TRUE(ParseDouble("1e308", &x));
  EXPECT_FALSE(ParseDouble("", &x));
  EXPECT_FALSE(ParseDouble("1.5 ", &x));
  EXPECT_FALSE(ParseDouble("0x10", &x));
  EXPECT_FALSE(ParseDouble("abc", &x));
}

}  // namespace
}  // namespace percal::analysis
