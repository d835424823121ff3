// Vectors and matrices in the sandbox (see sandbox_core.hpp, docs/sandbox.md): every operation
// charged to the instruction budgets, and none that runs for seconds inside one C call.
#include "grader/sandbox/sandbox_core.hpp"

namespace osclab::grader::sandbox {

#ifndef OSCLAB_SANDBOX_NO_MATRICES
// ---- Vectors and matrices: no O(n^3) work that runs for seconds inside one C call -------------
// A product costs entries(A) * max(rows(B), cols(B)) (+ the same the other way round, whichever
// way the operands conform); inverse, solve, pinv, svd, det and rank cost about 10 n^3 for an
// n x n matrix (n = the larger dimension), and m:norm(2) (an SVD) 10 max(r, c) min(r, c)^2.
// Calls over kMaxMatrixOperations are refused: robot matrices are 7 x 7, the limit allows
// products of ~450 x 450 and decompositions of ~200 x 200.
constexpr double kMaxMatrixOperations = 1e8;
enum MatrixOp { kProduct = 0, kCubic = 1, kNorm = 2 };

// Dimensions of a vector (n x 1) or matrix argument; false for anything else.
bool dimensionsOf(lua_State* L, int idx, double& rows, double& cols) {
  const lua::MatrixData* d = lua::testMatrix(L, idx);
  if (!d) d = lua::testVector(L, idx);
  if (!d) return false;
  rows = static_cast<double>(d->rows);
  cols = static_cast<double>(d->cols);
  return true;
}

void markMatrixRefused(lua_State* L, const char* what, double rows, double cols, double cost) {
  char buf[160];
  std::snprintf(buf, sizeof buf, "%s on a %.0f x %.0f operand (~%.2g operations, limit %.2g)", what,
                rows, cols, cost, kMaxMatrixOperations);
  markStop(L, Abort::Forbidden, std::string("forbidden: ") + buf +
                                    "; the sandbox refuses matrix operations that could run for "
                                    "seconds inside one call");
}

int sandboxMatrixOp(lua_State* L) {
  const int op = static_cast<int>(lua_tointeger(L, lua_upvalueindex(2)));
  const char* name = lua_tostring(L, lua_upvalueindex(3));
  double ra = 0, ca = 0, rb = 0, cb = 0, cost = 0;
  const bool a = dimensionsOf(L, 1, ra, ca);
  if (op == kProduct) {
    const bool b = dimensionsOf(L, 2, rb, cb);
    if (a && b) cost = ra * ca * std::max(rb, cb) + rb * cb * std::max(ra, ca);
  } else if (op == kCubic && a) {
    const double n = std::max(ra, ca);
    cost = 10 * n * n * n;
  } else if (op == kNorm && a && lua_type(L, 2) == LUA_TNUMBER && lua_tonumber(L, 2) == 2) {
    const double lo = std::min(ra, ca);
    cost = lo > 1 ? 10 * std::max(ra, ca) * lo * lo : 0;
  }
  if (cost > kMaxMatrixOperations) {
    markMatrixRefused(L, name, a ? ra : rb, a ? ca : cb, cost);
    raiseAbort(L, implOf(L));
  }
  charge(L, cost / kMatrixOpsPerUnit);  // allowed, but counted: a loop of them meets the budgets
  const int nargs = lua_gettop(L);
  lua_pushvalue(L, lua_upvalueindex(1));
  lua_insert(L, 1);
  return callOriginalWithPosition(L, nargs, LUA_MULTRET);
}

void wrapMatrixField(lua_State* L, int tableIdx, const char* field, int op, const char* name) {
  tableIdx = lua_absindex(L, tableIdx);
  if (lua_getfield(L, tableIdx, field) == LUA_TNIL) {
    lua_pop(L, 1);
    return;
  }
  lua_pushinteger(L, op);
  lua_pushstring(L, name);
  lua_pushcclosure(L, sandboxMatrixOp, 3);
  lua_setfield(L, tableIdx, field);
}

// For the vector or matrix on top of the stack: guards its product and its decompositions (in
// the methods table, upvalue 1 of its __index), then locks its metatable.
void guardMatrixType(lua_State* L) {
  if (!lua_getmetatable(L, -1)) return;
  const int mt = lua_gettop(L);
  wrapMatrixField(L, mt, "__mul", kProduct, "a matrix product");
  lua_getfield(L, mt, "__index");
  if (lua_iscfunction(L, -1) && lua_getupvalue(L, -1, 1)) {
    if (lua_istable(L, -1))
      for (const char* m : {"inverse", "solve", "pinv", "svd", "det", "rank"})
        wrapMatrixField(L, -1, m, kCubic, m);
    if (lua_istable(L, -1)) wrapMatrixField(L, -1, "norm", kNorm, "norm(2)");
    lua_pop(L, 1);
  }
  lua_settop(L, mt);
  lua_pushliteral(L, "locked");
  lua_setfield(L, mt, "__metatable");
  lua_pop(L, 1);
}

void guardMatrices(lua_State* L) {
  lua_getglobal(L, "vec");
  lockMetatable(L, "locked");  // the constructor tables' own metatables (__call)
  lua_newtable(L);
  lua_pushnumber(L, 0);
  lua_rawseti(L, -2, 1);
  lua_call(L, 1, 1);
  guardMatrixType(L);
  lua_pop(L, 1);
  lua_getglobal(L, "mat");
  lockMetatable(L, "locked");
  lua_newtable(L);
  lua_newtable(L);
  lua_pushnumber(L, 0);
  lua_rawseti(L, -2, 1);
  lua_rawseti(L, -2, 1);
  lua_call(L, 1, 1);
  guardMatrixType(L);
  lua_geti(L, -1, 1);  // a row view: its metatable is reachable too
  lockMetatable(L, "locked");
  lua_pop(L, 2);
}
#endif

}  // namespace osclab::grader::sandbox
