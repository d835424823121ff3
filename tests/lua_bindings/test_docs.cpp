// docs/lua_api.md cannot rot: every ```lua example in it runs here, in a fresh lab-script state,
// and must not raise (the examples assert what they show). The LuaLS annotation file and the
// docs cover every function the API registers.
#include <catch2/catch.hpp>
#include <fstream>
#include <set>
#include <sstream>

#include "lua_fixture.hpp"

using osclab::test::LuaFixture;

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Example {
  int line;          // first line of the code in the markdown file
  std::string code;  // padded with newlines so that error lines are the file's
};

std::vector<Example> luaExamples(const std::string& markdown) {
  std::vector<Example> out;
  std::istringstream in(markdown);
  std::string line, code;
  int number = 0, start = 0;
  bool inside = false;
  while (std::getline(in, line)) {
    ++number;
    if (!inside && line == "```lua") {
      inside = true;
      start = number + 1;
      code = std::string(size_t(number), '\n');
    } else if (inside && line == "```") {
      inside = false;
      out.push_back({start, code});
    } else if (inside) {
      code += line + "\n";
    }
  }
  return out;
}

/// Names of the functions in table `expr` (keys whose values are functions).
std::vector<std::string> functionsOf(LuaFixture& lua, const std::string& expr) {
  lua.run("local t, names = " + expr + ", {} for k, v in pairs(t) do if type(v) == 'function' then "
          "names[#names + 1] = k end end table.sort(names) return table.concat(names, ' ')", 1);
  std::istringstream in(lua_tostring(lua.L, -1));
  lua_pop(lua.L, 1);
  std::vector<std::string> names;
  for (std::string n; in >> n;) names.push_back(n);
  return names;
}

}  // namespace

TEST_CASE("every example in docs/lua_api.md runs", "[lua][docs]") {
  const std::string path = std::string(OSCLAB_SOURCE_DIR) + "/docs/lua_api.md";
  std::vector<Example> examples = luaExamples(readFile(path));
  REQUIRE(examples.size() >= 15);
  for (const Example& e : examples) {
    INFO("docs/lua_api.md:" << e.line);
    LuaFixture lua;
    lua.run("print = function() end");  // the examples print for the reader; keep the test log clean
    CHECK_NOTHROW(lua.run(e.code, 0, "@docs/lua_api.md"));
  }
}

TEST_CASE("the annotation file and the docs cover every function of the API", "[lua][docs]") {
  const std::string meta = readFile(std::string(OSCLAB_SOURCE_DIR) + "/docs/osclab.meta.lua");
  const std::string docs = readFile(std::string(OSCLAB_SOURCE_DIR) + "/docs/lua_api.md");
  LuaFixture lua;
  // The annotation file is Lua: it must at least parse.
  REQUIRE(luaL_loadbuffer(lua.L, meta.data(), meta.size(), "=osclab.meta.lua") == LUA_OK);
  lua_pop(lua.L, 1);
  // Functions of osclab, vec and mat (the plot functions included: docs/plots.md details them).
  for (const auto& [table, prefix] : std::vector<std::pair<std::string, std::string>>{
           {"osclab", "osclab."}, {"vec", "vec."}, {"mat", "mat."}}) {
    for (const std::string& name : functionsOf(lua, table)) {
      INFO(prefix << name);
      CHECK(meta.find("function " + prefix + name + "(") != std::string::npos);
      CHECK(docs.find(prefix + name) != std::string::npos);
    }
  }
  // Methods of every userdata type, from the methods tables behind their __index.
  lua.run(R"(
    local arm = osclab.two_link_arm()
    objects = { Vec = vec{1, 2}, Mat = mat{{1}}, Arm = arm, SpringMassDamper = osclab.spring_mass_damper(),
      Model = arm:model(), Trajectory = osclab.set_point{ q = {0, 0} },
      Controller = osclab.computed_torque{ kp = 1, kv = 1 },
      Result = osclab.simulate{ plant = arm, controller = osclab.zero_torque(), duration = 0.01 } }
    function methods_of(x)
      local names, mt = {}, getmetatable(x)
      local _, up = debug.getupvalue(mt.__index, 1)
      for k, v in pairs(up) do if type(v) == 'function' then names[#names + 1] = k end end
      table.sort(names)
      return table.concat(names, ' ')
    end
  )");
  for (const char* type : {"Vec", "Mat", "Arm", "SpringMassDamper", "Model", "Trajectory", "Controller", "Result"}) {
    lua.run(std::string("return methods_of(objects.") + type + ")", 1);
    std::istringstream in(lua_tostring(lua.L, -1));
    lua_pop(lua.L, 1);
    for (std::string m; in >> m;) {
      INFO(type << ":" << m);
      CHECK(meta.find(std::string("function ") + type + ":" + m + "(") != std::string::npos);
      CHECK(docs.find(m) != std::string::npos);
    }
  }
}
