// Untrusted names and links (grader/sandbox/untrusted.hpp, grader/grading/submission.hpp): what a student
// controls (file and folder names, messages, printed output) reaches no report raw, gradebook
// cells cannot become formulas, and a submission or class entry that is or holds a symbolic
// link, a FIFO, a socket or a device is refused with a message naming it. Correct solutions
// written on Windows (UTF-8 byte order mark, CRLF line endings) get full marks.
#include <catch2/catch.hpp>

#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "grader/grading/grading.hpp"
#include "grader/sandbox/untrusted.hpp"
#include "support.hpp"

namespace fs = std::filesystem;
using namespace osclab::grader;
using osclab::test::fixture;
using osclab::test::parseXml;
using osclab::test::readText;
using osclab::test::TempDir;
using osclab::test::writeText;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;

namespace {

// Invisible code points that reorder or break the text around them, UTF-8 encoded.
const std::vector<std::pair<std::string, std::string>> kInvisible = {
    {"\xc2\x9b", "\\u{009b}"},     {"\xd8\x9c", "\\u{061c}"},     {"\xe2\x80\x8e", "\\u{200e}"},
    {"\xe2\x80\x8f", "\\u{200f}"}, {"\xe2\x80\xa8", "\\u{2028}"}, {"\xe2\x80\xa9", "\\u{2029}"},
    {"\xe2\x80\xaa", "\\u{202a}"}, {"\xe2\x80\xab", "\\u{202b}"}, {"\xe2\x80\xac", "\\u{202c}"},
    {"\xe2\x80\xad", "\\u{202d}"}, {"\xe2\x80\xae", "\\u{202e}"}, {"\xe2\x81\xa6", "\\u{2066}"},
    {"\xe2\x81\xa7", "\\u{2067}"}, {"\xe2\x81\xa8", "\\u{2068}"}, {"\xe2\x81\xa9", "\\u{2069}"},
};

// What may appear in shown text: no C0 control but the allowed ones, no DEL, valid UTF-8
// (checked by nlohmann's strict encoder, a second decoder), and none of the invisible code points.
std::string firstUnsafe(const std::string& text, const std::string& allowedControls) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && allowedControls.find(static_cast<char>(c)) == std::string::npos) || c == 0x7f)
      return "control byte " + std::to_string(c) + " at " + std::to_string(i);
  }
  try {
    (void)nlohmann::json(text).dump();  // throws on invalid UTF-8
  } catch (const std::exception&) {
    return "invalid UTF-8";
  }
  for (const auto& [raw, escaped] : kInvisible)
    if (text.find(raw) != std::string::npos) return "raw " + escaped;
  return "";
}

// A name a student can give a file: ESC sequences, CR, LF, a bidirectional override (and a
// division slash U+2215, which looks like the '/' a file name cannot hold).
const std::string kHostileName = "x\x1b[2K\r  PASS  5\xe2\x88\x95" "5    hidden sum\n\xe2\x80\xae" "aul.lua";

// The sum lab (fixtures/sum/: one function, no simulation, quick to grade) copied to dir/lab/.
std::string writeSumLab(const TempDir& dir) {
  for (const char* f : {"sum_lab.lua", "reference.lua"}) writeText(dir / "lab/" + f, readText(fixture("sum/") + f));
  return dir / "lab/sum_lab.lua";
}

std::string refusal(const Lab& lab, const std::string& submission) {
  try {
    (void)readSubmission(lab, submission);
  } catch (const RefusedSubmission& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("not refused but failed: ") + e.what();
  }
  return "not refused";
}

std::vector<std::vector<std::string>> parseCsv(const std::string& text) {
  std::vector<std::vector<std::string>> rows(1);
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"') { field += '"'; ++i; }
      else if (c == '"') quoted = false;
      else field += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      rows.back().push_back(field); field.clear();
    } else if (c == '\n') {
      rows.back().push_back(field); field.clear(); rows.emplace_back();
    } else {
      field += c;
    }
  }
  if (rows.back().empty()) rows.pop_back();
  return rows;
}

}  // namespace

TEST_CASE("escapeName and escapeText show every control and invisible code point escaped", "[untrusted]") {
  std::string all;
  for (int c = 0; c < 0x20; ++c) all += static_cast<char>(c);
  all += '\x7f';
  for (const auto& [raw, escaped] : kInvisible) all += raw;
  all += "\xff\xc3(";  // not UTF-8
  const std::string name = escapeName(all), text = escapeText(all);
  CHECK(firstUnsafe(name, "") == "");
  CHECK(firstUnsafe(text, "\n\t") == "");
  CHECK_THAT(name, Contains("\\x1b") && Contains("\\x0d") && Contains("\\x0a") && Contains("\\x09") &&
                       Contains("\\x00") && Contains("\\x7f") && Contains("\\xff"));
  for (const auto& [raw, escaped] : kInvisible) CHECK_THAT(name, Contains(escaped));
  CHECK(text.find('\n') != std::string::npos);
  CHECK(text.find("\\x0a") == std::string::npos);
  // Text that is fine stays as it is, and escaping twice changes nothing.
  const std::string fine = "Jos\xc3\xa9 \xe4\xb8\xad\xe6\x96\x87 \xf0\x9f\x99\x82 a\\x1b";
  CHECK(escapeName(fine) == fine);
  CHECK(escapeName(name) == name);
  CHECK(escapeText(text) == text);
}

TEST_CASE("a hostile name reaches none of the four reports raw, and shows escaped in each", "[untrusted][reports]") {
  TempDir dir;
  auto lab = Lab::load(writeSumLab(dir));
  GradeReport r = ungradedReport(*lab, kHostileName, "");
  r.graded = true;
  r.problem = kHostileName + ":3: attempt to call a nil value\nsecond \x1b[1A line";
  r.shownProblem = r.problem;  // a visible check's run: the student reads it
  r.checks[0].output = "Test Failed: " + kHostileName + "\nYour code printed:\n\r  PASS  3/3\n";
  r.checks[0].printed = "\r\x1b[2K  PASS  3/3\n";
  const std::string escaped = escapeName(kHostileName);
  REQUIRE_THAT(escaped, Contains("\\x1b[2K\\x0d  PASS  5\xe2\x88\x95" "5    hidden sum\\x0a\\u{202e}aul.lua"));

  const std::string text = textReport(r, true);  // colour on: the grader's own ESCs, only before PASS/FAIL
  std::string withoutColour = text;
  for (const char* code : {"\x1b[31m", "\x1b[32m", "\x1b[33m", "\x1b[0m"})
    for (std::size_t p; (p = withoutColour.find(code)) != std::string::npos;) withoutColour.erase(p, std::strlen(code));
  CHECK(firstUnsafe(withoutColour, "\n") == "");
  CHECK_THAT(text, Contains("submission: " + escaped + "\n"));
  // No line a student wrote starts where the grader's PASS/FAIL lines start.
  std::istringstream lines(withoutColour);
  int verdictLines = 0;
  for (std::string line; std::getline(lines, line);)
    verdictLines += line.rfind("  PASS", 0) == 0 || line.rfind("  FAIL", 0) == 0;
  CHECK(verdictLines == static_cast<int>(r.checks.size()));

  const std::string json = resultsJson(r);
  CHECK(firstUnsafe(json, "\n") == "");
  const auto j = nlohmann::json::parse(json);
  CHECK(firstUnsafe(j["output"].get<std::string>(), "\n") == "");
  CHECK_THAT(j["output"].get<std::string>(), Contains("Submission: " + escaped));
  CHECK_THAT(j["output"].get<std::string>(), Contains("second \\x1b[1A line"));
  for (const auto& t : j["tests"]) CHECK(firstUnsafe(t["output"].get<std::string>(), "\n") == "");
  CHECK_THAT(j["tests"][0]["output"].get<std::string>(), Contains("\\x0d  PASS  3/3"));

  const std::string xml = junitXml(r);
  CHECK(firstUnsafe(xml, "\n") == "");
  std::string error;
  const auto elements = parseXml(xml, error);
  CHECK(error == "");
  bool named = false;
  for (const auto& e : elements) named |= e.name == "property" && e.attribute("value") == escaped;
  CHECK(named);
  CHECK_THAT(xml, Contains("<system-out>\\x0d\\x1b[2K  PASS  3/3\n</system-out>"));

  BatchRow row{kHostileName, kHostileName, r, "graded", r.problem};
  const std::string csv = gradebookCsv(*lab, {row});
  CHECK(firstUnsafe(csv, "\n") == "");
  const auto cells = parseCsv(csv);
  REQUIRE(cells.size() == 2);  // the header and one row: no name or reason broke a line
  REQUIRE(cells[1].size() == cells[0].size());
  CHECK(cells[1][0] == escaped);
  CHECK(cells[1][1] == escaped);
  // The reason on one line: its lines joined by spaces.
  CHECK_THAT(cells[1][5], StartsWith("x\\x1b[2K\\x0d  PASS") &&
                              Contains("aul.lua:3: attempt to call a nil value second \\x1b[1A line"));
}

TEST_CASE("gradebook text cells that a spreadsheet would take for a formula are quoted, numbers stay numbers",
          "[untrusted][reports]") {
  TempDir dir;
  auto lab = Lab::load(writeSumLab(dir));
  std::vector<BatchRow> rows;
  const std::vector<std::string> formulas = {"=HYPERLINK(\"http://evil/?\"&A1,\"grades\")", "+1+2", "-2+3",
                                             "@SUM(A1:A9)", "\tx", "\rx", "  =1+1", "=cmd|' /C calc'!A0"};
  for (const std::string& f : formulas) {
    GradeReport r = ungradedReport(*lab, f + ".lua", f);
    r.score = -1.5;  // a lab may take points: the score must still read as a number
    r.checks[0].score = -1.5;
    rows.push_back(BatchRow{f, f + ".lua", r, "graded", f});
  }
  const auto cells = parseCsv(gradebookCsv(*lab, rows));
  REQUIRE(cells.size() == formulas.size() + 1);
  for (std::size_t i = 0; i < formulas.size(); ++i) {
    INFO(formulas[i]);
    const auto& row = cells[i + 1];
    REQUIRE(row.size() == cells[0].size());
    for (std::size_t col : {0, 1, 5}) {  // student, file, reason
      // What a spreadsheet takes for a formula: = + - @ first (after spaces), or tab or CR.
      const std::string& cell = row[col];
      const std::size_t first = cell.find_first_not_of(' ');
      CHECK(std::string("=+-@\t\r").find(cell[first]) == std::string::npos);
      // Nothing else changed: without the guard, the cell is the escaped text.
      const std::string unguarded = cell[0] == '\'' ? cell.substr(1) : cell;
      CHECK(unguarded.rfind(escapeName(formulas[i]), 0) == 0);
    }
    for (std::size_t col : {2, 6}) {  // score, the first check's points: a number, unguarded
      CHECK(row[col][0] == '-');
      CHECK(std::stod(row[col]) == -1.5);
    }
    CHECK(row[3] == "5");  // max_score
  }
  // Ordinary names are left alone.
  GradeReport plain = ungradedReport(*lab, "alice/sum_lab.lua", "");
  const auto alice = parseCsv(gradebookCsv(*lab, {BatchRow{"alice", "alice/sum_lab.lua", plain, "graded", ""}}));
  CHECK(alice[1][0] == "alice");
  CHECK(alice[1][1] == "alice/sum_lab.lua");
}

TEST_CASE("a submission that is or holds a symbolic link, a FIFO or a socket is refused, naming it", "[untrusted][links]") {
  TempDir dir;
  auto lab = Lab::load(writeSumLab(dir));
  const std::string reference = dir / "lab/reference.lua";
  const std::string good = "return { sum = function(a, b) return a + b end }\n";

  fs::create_symlink(reference, dir / "file_link.lua");
  CHECK_THAT(refusal(*lab, dir / "file_link.lua"), Contains("file_link.lua is a symbolic link"));
  fs::create_directory_symlink(dir / "lab", dir / "folder_link");
  CHECK_THAT(refusal(*lab, dir / "folder_link"), Contains("folder_link is a symbolic link"));
  CHECK_THAT(refusal(*lab, dir / "folder_link/"), Contains("folder_link/ is a symbolic link"));

  writeText(dir / "linked_file/notes.txt", "");
  fs::create_symlink(reference, dir / "linked_file/sum_lab.lua");
  CHECK_THAT(refusal(*lab, dir / "linked_file"), Contains("linked_file/sum_lab.lua is a symbolic link"));

  writeText(dir / "nested/a/b/c/solution.lua", good);
  fs::create_directory_symlink(dir / "lab", dir / "nested/a/b/c/more");
  CHECK_THAT(refusal(*lab, dir / "nested"), Contains("nested/a/b/c/more is a symbolic link"));

  writeText(dir / "dangling/solution.lua", good);
  fs::create_symlink(dir / "nowhere", dir / "dangling/x");
  CHECK_THAT(refusal(*lab, dir / "dangling"), Contains("dangling/x is a symbolic link"));

  REQUIRE(::mkfifo((dir / "fifo.lua").c_str(), 0600) == 0);
  CHECK_THAT(refusal(*lab, dir / "fifo.lua"), Contains("fifo.lua is a FIFO (named pipe)"));
  writeText(dir / "with_fifo/solution.lua", good);
  REQUIRE(::mkfifo((dir / "with_fifo/pipe").c_str(), 0600) == 0);
  CHECK_THAT(refusal(*lab, dir / "with_fifo"), Contains("with_fifo/pipe is a FIFO (named pipe)"));

  writeText(dir / "with_socket/solution.lua", good);
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string socketPath = dir / "with_socket/sock";
  REQUIRE(socketPath.size() < sizeof addr.sun_path);
  std::strcpy(addr.sun_path, socketPath.c_str());
  REQUIRE(::bind(s, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0);
  ::close(s);
  CHECK_THAT(refusal(*lab, dir / "with_socket"), Contains("with_socket/sock is a socket"));

  // The same folders without the link are graded as usual.
  writeText(dir / "plain/solution.lua", good);
  const Solution ok = readSubmission(*lab, dir / "plain");
  CHECK(ok.display == "solution.lua");
  CHECK(ok.source == good);
}

TEST_CASE("a submission linked to the reference solution is refused and scores nothing", "[untrusted][links]") {
  TempDir dir;
  auto lab = Lab::load(writeSumLab(dir));
  fs::create_directory_symlink(dir / "lab", dir / "sub");
  const GradeReport r = gradeOneSubmission(*lab, dir / "sub", computeReferences(*lab, ""), "", 1);
  CHECK_FALSE(r.graded);
  CHECK(r.status == "forbidden");
  CHECK(r.score == 0);
  CHECK_THAT(r.problem, Contains("sub is a symbolic link"));
  for (const CheckReport& c : r.checks) CHECK_THAT(c.output, Contains("sub is a symbolic link"));
}

TEST_CASE("a class folder's links and FIFOs are rows that say why, the others are graded", "[untrusted][links][batch]") {
  TempDir dir;
  auto lab = Lab::load(writeSumLab(dir));
  const std::string good = "return { sum = function(a, b) return a + b end }\n";
  writeText(dir / "class/alice/sum_lab.lua", good);
  fs::create_directory_symlink(dir / "lab", dir / "class/bob");                 // class/bob -> the lab's folder
  fs::create_symlink(dir / "lab/reference.lua", dir / "class/carol.lua");      // a file linked to the reference
  writeText(dir / "class/dave/work/sum_lab.lua", good);
  fs::create_directory_symlink(dir / "lab", dir / "class/dave/work/ref");      // a link deep inside
  REQUIRE(::mkfifo((dir / "class/erin.lua").c_str(), 0600) == 0);
  writeText(dir / "class/" + kHostileName.substr(0, kHostileName.size() - 4) + "/s.lua", good);
  writeText(dir / "class/README.txt", "not a student");
  BatchOptions o;
  o.jobs = 2;
  o.gradebook = dir / "grades.csv";
  o.progress = false;
  const auto rows = gradeBatch(*lab, dir / "class", o);
  REQUIRE(rows.size() == 6);
  CHECK(rows[0].student == "alice");
  CHECK(rows[0].status == "graded");
  CHECK(rows[0].report.score == 5);
  for (std::size_t i : {1, 2, 3, 4}) {
    INFO(rows[i].student << ": " << rows[i].reason);
    CHECK(rows[i].status == "forbidden");
    CHECK(rows[i].report.score == 0);
  }
  CHECK(rows[1].student == "bob");
  CHECK_THAT(rows[1].reason, Contains("class/bob is a symbolic link"));
  CHECK(rows[2].student == "carol");
  CHECK_THAT(rows[2].reason, Contains("class/carol.lua is a symbolic link"));
  CHECK(rows[3].student == "dave");
  CHECK_THAT(rows[3].reason, Contains("class/dave/work/ref is a symbolic link"));
  CHECK(rows[4].student == "erin");
  CHECK_THAT(rows[4].reason, Contains("class/erin.lua is a FIFO"));
  CHECK(rows[5].student == escapeName(kHostileName.substr(0, kHostileName.size() - 4)));
  CHECK(rows[5].status == "graded");
  CHECK(rows[5].report.score == 5);

  const std::string csv = readText(dir / "grades.csv");
  CHECK(firstUnsafe(csv, "\n") == "");
  const auto cells = parseCsv(csv);
  REQUIRE(cells.size() == 7);
  for (const auto& row : cells) CHECK(row.size() == cells[0].size());
  CHECK(cells[2][4] == "forbidden");
  CHECK_THAT(cells[2][5], Contains("class/bob is a symbolic link"));
}

TEST_CASE("solutions and labs with a UTF-8 byte order mark and CRLF line endings get full marks", "[untrusted][windows]") {
  TempDir dir;
  const std::string bom = "\xEF\xBB\xBF";
  // The lab and its reference as a Windows editor saves them.
  std::string lab = readText(writeSumLab(dir)), crlfLab;
  for (char c : lab) crlfLab += c == '\n' ? std::string("\r\n") : std::string(1, c);
  writeText(dir / "lab/sum_lab.lua", bom + crlfLab);
  writeText(dir / "lab/reference.lua", bom + "return {\r\n  sum = function(a, b) return a + b end,\r\n}\r\n");
  auto loaded = Lab::load(dir / "lab/sum_lab.lua");
  for (const std::string& text : {bom + "return { sum = function(a, b) return a + b end }\n",
                                  std::string("local M = {}\r\nfunction M.sum(a, b)\r\n  return a + b\r\nend\r\nreturn M\r\n"),
                                  bom + "local M = {}\r\nfunction M.sum(a, b)\r\n  return a + b\r\nend\r\nreturn M\r\n"}) {
    writeText(dir / "sub/sum_lab.lua", text);
    const GradeReport r = gradeOneSubmission(*loaded, dir / "sub", computeReferences(*loaded, ""), "", 1);
    INFO(textReport(r, false));
    CHECK(r.fullMarks());
  }
  // Error line numbers stay right: the error is on line 3 of a BOM + CRLF file.
  writeText(dir / "sub/sum_lab.lua", bom + "local M = {}\r\nfunction M.sum(a, b)\r\n  return a + nil\r\nend\r\nreturn M\r\n");
  const GradeReport wrong = gradeOneSubmission(*loaded, dir / "sub", computeReferences(*loaded, ""), "", 1);
  CHECK(wrong.score == 0);
  CHECK_THAT(wrong.problem, Contains("sum_lab.lua:3: attempt to perform arithmetic on a nil value"));
  writeText(dir / "sub/sum_lab.lua", bom + "local M = {}\r\n\r\nfunction M.sum(a, b) return a + end\r\nreturn M\r\n");
  const GradeReport syntax = gradeOneSubmission(*loaded, dir / "sub", computeReferences(*loaded, ""), "", 1);
  CHECK_THAT(syntax.problem, Contains("sum_lab.lua:3:"));
  // The same for the lab: an error on line 2 of a BOM + CRLF lab.
  writeText(dir / "bad_lab.lua", bom + "local x = 1\r\nerror('broken here')\r\n");
  CHECK_THROWS_WITH(Lab::load(dir / "bad_lab.lua"), Contains("bad_lab.lua:2: broken here"));
  writeText(dir / "bad_syntax.lua", bom + "-- a comment\r\n\r\nlocal = 1\r\n");
  CHECK_THROWS_WITH(Lab::load(dir / "bad_syntax.lua"), Contains("bad_syntax.lua:3:"));
}
