// Nothing in the sandbox differs between two runs of the same code (see sandbox_core.hpp,
// docs/sandbox.md): tostring numbers objects instead of showing addresses, pairs and next visit
// keys in an order of the keys alone, and the random generator has a fixed seed.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

// ---- Determinism: no addresses, and an iteration order of the keys alone ----------------------
// Lua shows addresses (tostring({}) is "table: 0x55d1c3a0"), and they differ from one grading
// to the next (ASLR, the heap's history), so a solution could branch on them. The sandbox's
// tostring names objects by a per-state counter instead ("table: #12", numbered in the order
// tostring first meets them), and string.format's %s and %p go through it.

// Pushes the number of the object at idx, giving it the next one if it has none.
lua_Integer objectId(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kObjectIdsKey);
  lua_pushvalue(L, idx);
  lua_Integer id = 0;
  if (lua_rawget(L, -2) == LUA_TNUMBER) {
    id = lua_tointeger(L, -1);
  } else {
    id = ++implOf(L)->objectsNumbered;
    lua_pushvalue(L, idx);
    lua_pushinteger(L, id);
    lua_rawset(L, -4);
  }
  lua_pop(L, 2);
  return id;
}

// Converts the value at idx as tostring does, with a number for an address; pushes the string.
const char* toStringNoAddress(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  const int type = lua_type(L, idx);
  if (type == LUA_TNIL || type == LUA_TBOOLEAN || type == LUA_TNUMBER || type == LUA_TSTRING ||
      luaL_getmetafield(L, idx, "__tostring") != LUA_TNIL) {
    if (type != LUA_TNIL && type != LUA_TBOOLEAN && type != LUA_TNUMBER && type != LUA_TSTRING)
      lua_pop(L, 1);  // the __tostring luaL_getmetafield pushed
    return luaL_tolstring(L, idx, nullptr);  // no address in any of these
  }
  const lua_Integer id = objectId(L, idx);
  const int name = luaL_getmetafield(L, idx, "__name");
  if (name == LUA_TSTRING) {
    lua_pushfstring(L, "%s: #%I", lua_tostring(L, -1), static_cast<LUAI_UACINT>(id));
    lua_remove(L, -2);
  } else {
    if (name != LUA_TNIL) lua_pop(L, 1);
    lua_pushfstring(L, "%s: #%I", luaL_typename(L, idx), static_cast<LUAI_UACINT>(id));
  }
  return lua_tostring(L, -1);
}

int sandboxTostring(lua_State* L) {
  luaL_checkany(L, 1);
  lua_settop(L, 1);
  toStringNoAddress(L, 1);
  return 1;
}

// string.format: a %s of a value that is not a string or number is converted by the sandbox's
// tostring first, and %p (Lua 5.4's pointer) shows the value's number ("#12", or "(null)" for
// values that are not objects, as Lua prints).
int sandboxFormat(lua_State* L) {
  std::size_t flen = 0;
  const char* f = luaL_checklstring(L, 1, &flen);
  const int nargs = lua_gettop(L);
  bool pointers = false;
  int arg = 1;
  for (std::size_t i = 0; i < flen; ++i) {
    if (f[i] != '%') continue;
    if (++i < flen && f[i] == '%') continue;
    while (i < flen && std::strchr("-+ #0123456789.", f[i])) ++i;  // flags, width, precision
    if (i >= flen || ++arg > nargs) break;                         // the original raises
    const int type = lua_type(L, arg);
    if (f[i] == 'p') {
      pointers = true;
      if (type == LUA_TNIL || type == LUA_TBOOLEAN || type == LUA_TNUMBER) lua_pushliteral(L, "(null)");
      else lua_pushfstring(L, "#%I", static_cast<LUAI_UACINT>(objectId(L, arg)));
      lua_replace(L, arg);
    } else if (f[i] == 's' && type != LUA_TSTRING && type != LUA_TNUMBER) {
      toStringNoAddress(L, arg);
      lua_replace(L, arg);
    }
  }
  if (pointers) {  // %p becomes %s over the strings put in the arguments' places
    luaL_Buffer b;
    luaL_buffinit(L, &b);
    for (std::size_t i = 0; i < flen; ++i) {
      luaL_addchar(&b, f[i]);
      if (f[i] != '%' || i + 1 >= flen) continue;
      luaL_addchar(&b, f[++i]);
      if (f[i] == '%') continue;
      while (i + 1 < flen && std::strchr("-+ #0123456789.", f[i])) luaL_addchar(&b, f[++i]);
      if (f[i] == 'p') {
        luaL_buffsub(&b, 1);
        luaL_addchar(&b, 's');
      }
    }
    luaL_pushresult(&b);
    lua_replace(L, 1);
  }
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  return callOriginalWithPosition(L, nargs, 1);
}

// Lua's next visits a table's hash part in slot order, and a key's slot depends on its hash: for
// strings on a seed Lua makes per state from the time and addresses (luai_makeseed; Debian's
// liblua5.4 offers no way to set it), for tables, functions and userdata on their address. So
// pairs over string keys could run in another order at the next grading. The sandbox's next and
// pairs visit the keys in an order of the keys alone: numbers ascending, then false and true,
// then strings in byte order, then every other key (tables, functions, userdata, coroutines) in
// Lua's own order, which can still differ between runs (docs/sandbox.md).
struct KeyRank {
  int rank;             // 0 number, 1 boolean, 2 string, 3 other
  bool isInteger;
  lua_Integer integer;
  double number;        // also false = 0, true = 1
  const char* bytes;    // a string key's bytes (the key table keeps it alive while sorting)
  std::size_t length;
  lua_Integer raw;      // its place in Lua's own order: the tie-break among "other" keys
};

bool keyBefore(const KeyRank& a, const KeyRank& b) {
  if (a.rank != b.rank) return a.rank < b.rank;
  switch (a.rank) {
    case 0:
      if (a.isInteger && b.isInteger) return a.integer < b.integer;
      if (a.number != b.number) return a.number < b.number;
      if (a.isInteger != b.isInteger) return a.isInteger;  // 2 before 2.0 never happens: one key
      return a.integer < b.integer;
    case 1: return a.number < b.number;
    case 2: {
      const int c = std::memcmp(a.bytes, b.bytes, std::min(a.length, b.length));
      return c != 0 ? c < 0 : a.length < b.length;
    }
    default: return a.raw < b.raw;
  }
}

KeyRank rankOf(lua_State* L, int idx, lua_Integer raw) {
  KeyRank k{3, false, 0, 0, nullptr, 0, raw};
  switch (lua_type(L, idx)) {
    case LUA_TNUMBER:
      k.rank = 0;
      k.isInteger = lua_isinteger(L, idx);
      if (k.isInteger) k.integer = lua_tointeger(L, idx);
      k.number = lua_tonumber(L, idx);
      break;
    case LUA_TBOOLEAN:
      k.rank = 1;
      k.number = lua_toboolean(L, idx);
      break;
    case LUA_TSTRING:
      k.rank = 2;
      k.bytes = lua_tolstring(L, idx, &k.length);
      break;
    default: break;
  }
  return k;
}

// Pushes a sequence of the keys of the table at idx in the sandbox's order; charges the sort.
void pushOrderedKeys(lua_State* L, int idx) {
  idx = lua_absindex(L, idx);
  lua_newtable(L);  // the keys in Lua's own order
  const int raw = lua_gettop(L);
  lua_Integer n = 0;
  lua_pushnil(L);
  while (lua_next(L, idx)) {
    lua_pop(L, 1);
    lua_pushvalue(L, -1);
    lua_rawseti(L, raw, ++n);
  }
  charge(L, static_cast<double>(n) * (1 + std::log2(static_cast<double>(n) + 1)));
  // Ranks in Lua-owned memory (a userdata): nothing to free if an allocation below fails.
  auto* ranks = static_cast<KeyRank*>(lua_newuserdatauv(L, sizeof(KeyRank) * static_cast<std::size_t>(n), 0));
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, raw, i);
    ranks[i - 1] = rankOf(L, -1, i);  // a string's bytes stay valid: the raw table holds it
    lua_pop(L, 1);
  }
  std::sort(ranks, ranks + n, keyBefore);
  lua_createtable(L, static_cast<int>(std::min<lua_Integer>(n, 1 << 30)), 0);
  for (lua_Integer i = 1; i <= n; ++i) {
    lua_rawgeti(L, raw, ranks[i - 1].raw);
    lua_rawseti(L, -2, i);
  }
  lua_replace(L, raw);
  lua_settop(L, raw);
}

// From place *pos of the ordered keys at `order`, pushes the next key of table t that is still
// present and its value (returns 2), or nil (returns 1); *pos is left on the key returned.
int pushNextOrdered(lua_State* L, int t, int order, lua_Integer* pos) {
  const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, order));
  while (*pos < n) {
    lua_rawgeti(L, order, ++*pos);
    lua_pushvalue(L, -1);
    if (lua_rawget(L, t) != LUA_TNIL) return 2;
    lua_pop(L, 2);
  }
  lua_pushnil(L);
  return 1;
}

// The iterator pairs returns: upvalue 1 the ordered keys, upvalue 2 the place reached.
int pairsStep(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_Integer pos = lua_tointeger(L, lua_upvalueindex(2));
  const int results = pushNextOrdered(L, 1, lua_upvalueindex(1), &pos);
  lua_pushinteger(L, pos);
  lua_replace(L, lua_upvalueindex(2));
  return results;
}

int pairsContinuation(lua_State*, int, lua_KContext) { return 3; }

int sandboxPairs(lua_State* L) {
  luaL_checkany(L, 1);
  if (luaL_getmetafield(L, 1, "__pairs") != LUA_TNIL) {  // as Lua's own pairs
    lua_pushvalue(L, 1);
    lua_callk(L, 1, 3, 0, pairsContinuation);
    return 3;
  }
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_settop(L, 1);
  pushOrderedKeys(L, 1);
  lua_pushinteger(L, 0);
  lua_pushcclosure(L, pairsStep, 2);
  lua_pushvalue(L, 1);
  lua_pushnil(L);
  return 3;
}

// next(t, k): the key after k in the sandbox's order. The ordered keys of the last table
// traversed are kept (registry[&kNextKey] = { t, keys, place }), so `for k, v in next, t`
// costs what pairs does; another table, or a key that is not the last one returned, orders the
// keys again.

int sandboxNext(lua_State* L) {
  luaL_checktype(L, 1, LUA_TTABLE);
  lua_settop(L, 2);
  lua_rawgetp(L, LUA_REGISTRYINDEX, &kNextKey);  // 3
  lua_rawgeti(L, 3, 1);                          // 4: the table last traversed
  lua_rawgeti(L, 3, 2);                          // 5: its ordered keys
  lua_rawgeti(L, 3, 3);
  lua_Integer pos = lua_tointeger(L, -1);
  lua_pop(L, 1);
  bool continued = false;
  if (!lua_isnil(L, 2) && lua_rawequal(L, 4, 1)) {
    lua_rawgeti(L, 5, pos);
    continued = lua_rawequal(L, -1, 2);
    lua_pop(L, 1);
  }
  if (!continued) {
    lua_settop(L, 3);
    pushOrderedKeys(L, 1);  // 4
    lua_pushvalue(L, 1);
    lua_rawseti(L, 3, 1);
    lua_pushvalue(L, 4);
    lua_rawseti(L, 3, 2);
    lua_pushvalue(L, 4);    // 5, as above
    pos = 0;
    if (!lua_isnil(L, 2)) {
      const lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, 5));
      while (pos < n && (lua_rawgeti(L, 5, ++pos), !lua_rawequal(L, -1, 2))) lua_pop(L, 1);
      if (!lua_rawequal(L, -1, 2)) return luaL_error(L, "invalid key to 'next'");
      lua_pop(L, 1);
    }
  }
  const int results = pushNextOrdered(L, 1, 5, &pos);
  lua_pushinteger(L, pos);
  lua_rawseti(L, 3, 3);
  return results;
}

// Library functions that scan their string arguments or push many results without allocating
// (tonumber, utf8.len/offset/codepoint/char, string.byte/char/unpack): charged one unit per
// kBytesPerUnit bytes of their string arguments, before, and one per result, after.
int sandboxScanning(lua_State* L) {
  const int nargs = lua_gettop(L);
  double bytes = 0;
  for (int i = 1; i <= nargs; ++i)
    if (lua_type(L, i) == LUA_TSTRING) bytes += static_cast<double>(lua_rawlen(L, i));
  charge(L, bytes / kBytesPerUnit);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  const int results = callOriginalWithPosition(L, nargs, LUA_MULTRET);
  charge(L, results);
  return results;
}

// math.randomseed() without a seed would seed from the clock: grading must be deterministic.
int sandboxRandomseed(lua_State* L) {
  if (lua_gettop(L) == 0) lua_pushinteger(L, 0);
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  lua_call(L, nargs, LUA_MULTRET);
  return lua_gettop(L);
}


}  // namespace osclab::grader::sandbox
