// The page's text (report/page.hpp): escaping of everything a lab or a solution wrote, the data
// the script reads, links that work from disk.
#include <catch2/catch.hpp>

#include "report/page.hpp"

using namespace osclab::report;

namespace {

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("HTML escaping replaces the five characters that can start markup or end an attribute", "[report]") {
  CHECK(escapeHtml("a<b>&\"c'") == "a&lt;b&gt;&amp;&quot;c&#39;");
  CHECK(escapeHtml("plain text, 1.5 m") == "plain text, 1.5 m");
}

TEST_CASE("the script's JSON cannot end its element and reads back unchanged", "[report]") {
  const Json j{{"label", "</script><script>alert(1)</script><!--"}, {"n", {1, 2.5, -3}}, {"amp", "a & b"}};
  const std::string text = scriptSafeJson(j);
  CHECK(text.find('<') == std::string::npos);
  CHECK(text.find('>') == std::string::npos);
  CHECK(text.find('&') == std::string::npos);
  CHECK(Json::parse(text) == j);
}

TEST_CASE("every text of a page is escaped: a hostile solution adds no element", "[report]") {
  const std::string evil = "<script>alert(1)</script><img src=x onerror=alert(2)>";
  ReportPage p;
  p.title = "Lab " + evil;
  p.handoutHref = "../docs/a\" onclick=\"x.md";
  p.handoutName = evil;
  p.solution = evil + ".lua";
  p.solutionNote = "(yours)";
  p.functions = {evil};
  p.table = {{"experiment", "status"}, {evil, evil}};
  p.notes = {"run: your code printed:\n  " + evil};
  p.summary = {evil};
  p.checks = {{"FAIL", "0/1", evil, evil}};
  p.score = evil;
  Json sim{{"label", evil}, {"status", "diverged"}, {"reason", evil}, {"end", 0.5}, {"kind", "arm"}, {"dim", 2},
           {"points", 2}, {"t", {0, 0.5}}, {"joints", {0, 0, 10000, 0, 0, 0, 0, 10000}},
           {"series", Json::array({{{"name", "tau"}, {"unit", evil}, {"components", Json::array({{{"t", {0, 0.5}}, {"v", {1, 2}}}})}}})}};
  p.experiments = {ExperimentView{evil, evil, evil, Json{{"simulations", {sim}}, {"omitted", 0}}}};
  p.files = {evil + ".png"};
  const std::string html = renderHtml(p);
  CHECK(count(html, "<script") == 2);  // the page's data and its own script
  CHECK(count(html, "<img") == 0);
  CHECK(html.find("onclick=\"") == std::string::npos);
  CHECK(html.find("&lt;script&gt;alert(1)&lt;/script&gt;") != std::string::npos);
}

TEST_CASE("links are relative to the report's folder and percent-encoded", "[report]") {
  CHECK(relativeHref("/course/docs/labs/03.md", "/course/out/03") == "../../docs/labs/03.md");
  CHECK(relativeHref("/course/my notes#1.md", "/course") == "my%20notes%231.md");
  CHECK(percentEncode("a b/c?.png") == "a%20b/c%3F.png");
}
