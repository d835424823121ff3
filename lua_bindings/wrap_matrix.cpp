// Vectors and matrices for Lua: vec{...} and mat{{...}, ...} over Eigen.
// A vector is a column (n x 1) everywhere it meets a matrix: M * v is a vector, v:transpose() is
// a 1 x n matrix. Indices are 1-based, as in Lua: v[i], m[i][j] (m[i] is a live view of row i).
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "lua_bindings/bindings.hpp"
#include "lua_bindings/matrix.hpp"
#include "lua_bindings/osclab_lua.hpp"

extern "C" {
#include <lualib.h>
}

namespace osclab::lua {

const TypeInfo kVectorType{"osclab.Vector", "vector"};
const TypeInfo kMatrixType{"osclab.Matrix", "matrix"};
static const TypeInfo kRowType{"osclab.MatrixRow", "matrix row"};

namespace {

/// Entries of vectors and matrices read per unit of work charged to a sandbox (lua::chargeWork):
/// reading and adding four doubles takes about as long as one fast Lua instruction.
constexpr double kEntriesPerUnit = 4;

struct RowView {
  MatrixData* m;     // kept alive by the view's user value 1
  lua_Integer row;   // 0-based
};

MatrixData* newData(lua_State* L, Eigen::Index rows, Eigen::Index cols, const TypeInfo& type) {
  auto* d = static_cast<MatrixData*>(
      lua_newuserdatauv(L, sizeof(MatrixData) + sizeof(double) * size_t(rows * cols), 0));
  d->rows = rows;
  d->cols = cols;
  pushMetatable(L, type);
  lua_setmetatable(L, -2);
  return d;
}

/// Argument 1 of a metamethod or method of `type`. Lua passes the object whose metatable holds the
/// metamethod, but one can also be called directly (mt.__index(x, k) in a lab's state, where
/// metatables are not locked), so the type is always checked: a value of another type is a type
/// error, never a cast.
void* selfOf(lua_State* L, const TypeInfo& type) {
  void* p = testUserdata(L, 1, type);
  if (!p) typeError(L, 1, type.name);
  return p;
}

/// True if the running metamethod was called by the iterator of ipairs, which reads t[1], t[2],
/// ... until the first nil: there the index past the end reads nil instead of raising the
/// out-of-range error, so `for i, x in ipairs(v)` works over vectors, matrices and rows.
bool calledByIpairs(lua_State* L) {
  static const lua_CFunction iterator = [] {
    lua_CFunction f = nullptr;
    if (lua_State* T = luaL_newstate()) {
      luaopen_base(T);
      lua_getfield(T, -1, "ipairs");
      lua_newtable(T);
      if (lua_pcall(T, 1, 1, 0) == LUA_OK) f = lua_tocfunction(T, -1);
      lua_close(T);
    }
    return f;
  }();
  lua_Debug ar;
  if (!iterator || !lua_getstack(L, 1, &ar) || !lua_getinfo(L, "f", &ar)) return false;
  const bool byIpairs = lua_tocfunction(L, -1) == iterator;
  lua_pop(L, 1);
  return byIpairs;
}

/// Index `idx` is the one just past a dimension of `size`, read by ipairs.
bool pastTheEndForIpairs(lua_State* L, int idx, lua_Integer size) {
  return lua_isinteger(L, idx) && lua_tointeger(L, idx) == size + 1 && calledByIpairs(L);
}

}  // namespace

/// Charges the work of reading `entries` entries (a sandbox's budgets count it; elsewhere free).
static void chargeEntries(lua_State* L, double entries) { chargeWork(L, entries / kEntriesPerUnit); }

MatrixData* newVector(lua_State* L, Eigen::Index n) { return newData(L, n, 1, kVectorType); }
MatrixData* newMatrix(lua_State* L, Eigen::Index rows, Eigen::Index cols) {
  return newData(L, rows, cols, kMatrixType);
}
MatrixData* testVector(lua_State* L, int idx) {
  return static_cast<MatrixData*>(testUserdata(L, idx, kVectorType));
}
MatrixData* testMatrix(lua_State* L, int idx) {
  return static_cast<MatrixData*>(testUserdata(L, idx, kMatrixType));
}

std::string describeShape(lua_State* L, int idx) {
  if (auto* v = testVector(L, idx)) return cat("vector(", v->rows, ")");
  if (auto* m = testMatrix(L, idx)) return cat("matrix ", m->rows, "x", m->cols);
  if (lua_type(L, idx) == LUA_TNUMBER) return "number";
  return typeName(L, idx);
}

// ---- Conversions -----------------------------------------------------------------------------

static bool tableToVector(lua_State* L, int idx, Vec& out, std::string& error) {
  idx = lua_absindex(L, idx);
  lua_Integer n = static_cast<lua_Integer>(lua_rawlen(L, idx));
  if (n == 0) {
    lua_pushnil(L);
    if (lua_next(L, idx)) {
      lua_pop(L, 2);
      error = "table is not a sequence of numbers (it has non-integer keys)";
      return false;
    }
    out.resize(0);
    return true;
  }
  out.resize(n);
  for (lua_Integer i = 1; i <= n; ++i) {
    if (lua_rawgeti(L, idx, i) != LUA_TNUMBER) {
      error = cat("element ", i, " must be a number, got ", typeName(L, -1));
      lua_pop(L, 1);
      return false;
    }
    out(i - 1) = lua_tonumber(L, -1);
    lua_pop(L, 1);
  }
  return true;
}

bool toVector(lua_State* L, int idx, Vec& out, std::string& error) {
  if (auto* v = testVector(L, idx)) {
    chargeEntries(L, double(v->rows));
    out = v->vec();
    return true;
  }
  if (auto* m = testMatrix(L, idx)) {
    if (m->cols != 1) {
      error = cat("vector expected, got matrix ", m->rows, "x", m->cols);
      return false;
    }
    chargeEntries(L, double(m->rows));
    out = m->vec();
    return true;
  }
  if (lua_type(L, idx) == LUA_TTABLE && !lua_getmetatable(L, idx)) {
    chargeEntries(L, double(lua_rawlen(L, idx)));
    return tableToVector(L, idx, out, error);
  }
  if (lua_type(L, idx) == LUA_TTABLE) lua_pop(L, 1);  // the metatable lua_getmetatable pushed
  error = "vector expected, got " + typeName(L, idx);
  return false;
}

bool toMatrix(lua_State* L, int idx, Mat& out, std::string& error) {
  idx = lua_absindex(L, idx);
  if (auto* m = testMatrix(L, idx)) {
    chargeEntries(L, double(m->rows) * double(m->cols));
    out = m->map();
    return true;
  }
  if (auto* v = testVector(L, idx)) {
    chargeEntries(L, double(v->rows));
    out = v->map();
    return true;
  }
  if (lua_type(L, idx) != LUA_TTABLE) {
    error = "matrix expected, got " + typeName(L, idx);
    return false;
  }
  lua_Integer rows = static_cast<lua_Integer>(lua_rawlen(L, idx));
  Vec row;
  for (lua_Integer i = 1; i <= rows; ++i) {
    lua_rawgeti(L, idx, i);
    std::string rowError;
    if (!toVector(L, -1, row, rowError)) {
      lua_pop(L, 1);
      error = cat("row ", i, ": ", rowError == "vector expected, got number"
                                       ? "table of rows expected (mat{{1, 2}, {3, 4}}), got a number"
                                       : rowError);
      return false;
    }
    lua_pop(L, 1);
    if (i == 1) out.resize(rows, row.size());
    if (row.size() != out.cols()) {
      error = cat("row ", i, " has ", row.size(), " entries, row 1 has ", out.cols());
      return false;
    }
    out.row(i - 1) = row.transpose();
  }
  if (rows == 0) out.resize(0, 0);
  return true;
}

Vec argVector(lua_State* L, int idx) {
  Vec v;
  std::string error;
  if (!toVector(L, idx, v, error)) throw ArgError(idx, error);
  return v;
}

Mat argMatrix(lua_State* L, int idx) {
  Mat m;
  std::string error;
  if (!toMatrix(L, idx, m, error)) throw ArgError(idx, error);
  return m;
}

// ---- The contract's push/check -------------------------------------------------------------

void pushVector(lua_State* L, const Vec& v) {
  MatrixData* d = newVector(L, v.size());
  if (v.size()) std::memcpy(d->data(), v.data(), sizeof(double) * size_t(v.size()));
}

void pushMatrix(lua_State* L, const Mat& m) {
  MatrixData* d = newMatrix(L, m.rows(), m.cols());
  if (m.size()) std::memcpy(d->data(), m.data(), sizeof(double) * size_t(m.size()));
}

bool isVector(lua_State* L, int idx) { return testVector(L, idx) != nullptr; }
bool isMatrix(lua_State* L, int idx) { return testMatrix(L, idx) != nullptr; }

Vec checkVector(lua_State* L, int idx) {
  Vec v;
  {
    std::string error;
    if (toVector(L, idx, v, error)) return v;
    lua_pushstring(L, error.c_str());
  }
  v.resize(0);  // frees; nothing with a destructor holds memory across the longjmp
  luaL_argerror(L, idx, lua_tostring(L, -1));
  return v;
}

Mat checkMatrix(lua_State* L, int idx) {
  Mat m;
  {
    std::string error;
    if (toMatrix(L, idx, m, error)) return m;
    lua_pushstring(L, error.c_str());
  }
  m.resize(0, 0);
  luaL_argerror(L, idx, lua_tostring(L, -1));
  return m;
}

namespace {

// ---- Printing --------------------------------------------------------------------------------

/// Long vectors and matrices (recorded channels) print their first and last entries only.
constexpr Eigen::Index kPrintAll = 20, kPrintHead = 8, kPrintTail = 3;

/// The indices of 0..n-1 that are printed, with -1 where the ones in between are left out.
std::vector<Eigen::Index> shownIndices(Eigen::Index n) {
  std::vector<Eigen::Index> idx;
  for (Eigen::Index i = 0; i < n; i = (n > kPrintAll && i == kPrintHead - 1) ? n - kPrintTail : i + 1) {
    idx.push_back(i);
    if (n > kPrintAll && i == kPrintHead - 1) idx.push_back(-1);
  }
  return idx;
}

/// Long rows AND long columns are cut: the text is bounded whatever the shape (a 1 x 10^6 matrix
/// prints 12 cells, not a million).
std::string formatMatrix(const Eigen::Ref<const Mat>& m, bool asVector) {
  const Eigen::Index n = m.rows();
  if (asVector) {
    std::string s = "vec{ ";
    for (Eigen::Index i : shownIndices(n)) s += (s.size() > 5 ? ", " : "") + (i < 0 ? "..." : formatNumber(m(i, 0)));
    s += n ? " }" : "}";
    return n > kPrintAll ? s + cat(" -- vector(", n, ")") : s;
  }
  if (m.rows() == 0 || m.cols() == 0) return cat("mat{} -- ", m.rows(), "x", m.cols());
  const std::vector<Eigen::Index> rows = shownIndices(m.rows()), cols = shownIndices(m.cols());
  std::vector<std::vector<std::string>> cells(rows.size(), std::vector<std::string>(cols.size()));
  std::vector<size_t> width(cols.size(), 0);
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < cols.size() && rows[r] >= 0; ++c) {
      cells[r][c] = cols[c] < 0 ? "..." : formatNumber(m(rows[r], cols[c]));
      width[c] = std::max(width[c], cells[r][c].size());
    }
  std::string s = "mat{ ";
  for (size_t r = 0; r < rows.size(); ++r) {
    if (rows[r] < 0) {
      s += ",\n     ...";
      continue;
    }
    s += r ? ",\n     { " : "{ ";
    for (size_t c = 0; c < cols.size(); ++c)
      s += std::string(width[c] - cells[r][c].size(), ' ') + cells[r][c] + (c + 1 < cols.size() ? ", " : " }");
  }
  s += " }";
  return m.rows() > kPrintAll || m.cols() > kPrintAll ? s + cat(" -- matrix ", m.rows(), "x", m.cols()) : s;
}

int tostringVector(lua_State* L) {
  auto* d = static_cast<MatrixData*>(selfOf(L, kVectorType));
  std::string s = formatMatrix(d->map(), true);
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}

int tostringMatrix(lua_State* L) {
  auto* d = static_cast<MatrixData*>(selfOf(L, kMatrixType));
  std::string s = formatMatrix(d->map(), false);
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}

// ---- Arithmetic ------------------------------------------------------------------------------

struct Operand {
  MatrixData* m = nullptr;  // nullptr: a scalar
  double s = 0;
  bool isVector = false;
};

/// The operator's symbol in messages ("add" -> "+").
const char* symbolOf(const std::string& op) {
  return op == "add" ? "+" : op == "subtract" ? "-" : op == "multiply" ? "*" : op == "divide" ? "/" : "==";
}

/// Operand idx (1: left, 2: right) of a binary metamethod. Lua does not tell a metamethod the
/// operand's variable name (its own "local 'lambda'"), so a wrong one is described by its side
/// and the whole expression's shapes: "attempt to add a nil value (the right operand of
/// vector(2) + nil: a variable or field that is not set?)".
Operand operand(lua_State* L, int idx, const char* op) {
  Operand o;
  if (lua_type(L, idx) == LUA_TNUMBER) {
    o.s = lua_tonumber(L, idx);
  } else if ((o.m = testVector(L, idx))) {
    o.isVector = true;
  } else if (!(o.m = testMatrix(L, idx))) {
    const int type = lua_type(L, idx);
    const std::string what = type == LUA_TNIL ? "nil value" : typeName(L, idx);
    std::string where;
    if (std::strcmp(op, "negate") != 0) {
      const std::string left = describeShape(L, 1), right = describeShape(L, 2);
      where = cat(" (the ", idx == 1 ? "left" : "right", " operand of ", left, " ", symbolOf(op), " ", right,
                  type == LUA_TNIL ? ": a variable or field that is not set?"
                  : type == LUA_TTABLE ? ": make it a vector with vec{...} or a matrix with mat{...}" : "", ")");
    }
    throw LuaError(cat("attempt to ", op, " a ", what, where));
  }
  if (o.m) chargeEntries(L, double(o.m->rows) * double(o.m->cols));
  return o;
}

/// The operands of a binary metamethod: Lua calls it when one of them is a vector or matrix, but
/// a direct call may pass two numbers.
void needMatrixOperand(const Operand& a, const Operand& b, const char* op) {
  if (!a.m && !b.m) throw LuaError(cat("attempt to ", op, " two numbers with a vector or matrix operation"));
}

MatrixData* newResult(lua_State* L, Eigen::Index rows, Eigen::Index cols, bool asVector) {
  return asVector && cols == 1 ? newVector(L, rows) : newMatrix(L, rows, cols);
}

std::string shapeOf(const Operand& o) {
  if (!o.m) return "number";
  return o.isVector ? cat("vector(", o.m->rows, ")") : cat("matrix ", o.m->rows, "x", o.m->cols);
}

template <bool Subtract>
int addOrSubtract(lua_State* L) {
  const char* op = Subtract ? "subtract" : "add";
  Operand a = operand(L, 1, op), b = operand(L, 2, op);
  needMatrixOperand(a, b, op);
  const char* sign = Subtract ? " - " : " + ";
  if (a.m && b.m) {
    if (a.m->rows != b.m->rows || a.m->cols != b.m->cols)
      throw OperandsRefused(cat("size mismatch in ", shapeOf(a), sign, shapeOf(b)));
    MatrixData* r = newResult(L, a.m->rows, a.m->cols, a.isVector || b.isVector);
    if (Subtract) r->map().noalias() = a.m->map() - b.m->map();
    else r->map().noalias() = a.m->map() + b.m->map();
  } else if (a.m) {  // matrix +- scalar: element-wise
    MatrixData* r = newResult(L, a.m->rows, a.m->cols, a.isVector);
    r->map() = a.m->map().array() + (Subtract ? -b.s : b.s);
  } else {
    MatrixData* r = newResult(L, b.m->rows, b.m->cols, b.isVector);
    if (Subtract) r->map() = a.s - b.m->map().array();
    else r->map() = a.s + b.m->map().array();
  }
  return 1;
}

int multiply(lua_State* L) {
  Operand a = operand(L, 1, "multiply"), b = operand(L, 2, "multiply");
  needMatrixOperand(a, b, "multiply");
  if (!a.m || !b.m) {
    const Operand& m = a.m ? a : b;
    double s = a.m ? b.s : a.s;
    MatrixData* r = newResult(L, m.m->rows, m.m->cols, m.isVector);
    r->map().noalias() = s * m.m->map();
    return 1;
  }
  if (a.isVector && b.isVector && b.m->rows != 1)
    throw LuaError(cat("cannot multiply ", shapeOf(a), " by ", shapeOf(b),
                       ": use v:dot(w) for the dot product, v:cmul(w) element-wise, or "
                       "v * w:transpose() for the outer product"));
  if (a.m->cols != b.m->rows)
    throw OperandsRefused(cat("size mismatch in ", shapeOf(a), " * ", shapeOf(b), ": ", a.m->cols,
                              " columns against ", b.m->rows, " rows"));
  MatrixData* r = newResult(L, a.m->rows, b.m->cols, b.isVector);
  r->map().noalias() = a.m->map() * b.m->map();
  return 1;
}

int divide(lua_State* L) {
  Operand a = operand(L, 1, "divide"), b = operand(L, 2, "divide");
  if (!a.m || b.m)
    throw LuaError(cat("cannot divide ", shapeOf(a), " by ", shapeOf(b),
                       ": only division by a number is defined (use m:solve(b) or m:inverse())"));
  MatrixData* r = newResult(L, a.m->rows, a.m->cols, a.isVector);
  r->map() = a.m->map() / b.s;
  return 1;
}

int unaryMinus(lua_State* L) {
  Operand a = operand(L, 1, "negate");
  if (!a.m) throw LuaError("attempt to negate a number with a vector or matrix operation");
  MatrixData* r = newResult(L, a.m->rows, a.m->cols, a.isVector);
  r->map() = -a.m->map();
  return 1;
}

int equal(lua_State* L) {
  Operand a = operand(L, 1, "compare"), b = operand(L, 2, "compare");
  lua_pushboolean(L, a.m && b.m && a.isVector == b.isVector && a.m->rows == b.m->rows &&
                         a.m->cols == b.m->cols && a.m->map() == b.m->map());
  return 1;
}

int lengthOf(lua_State* L) {
  MatrixData* d = testVector(L, 1);
  if (!d) d = static_cast<MatrixData*>(selfOf(L, kMatrixType));
  lua_pushinteger(L, d->rows);
  return 1;
}

// ---- Indexing --------------------------------------------------------------------------------

/// A 1-based index into a dimension of `size`, returned 0-based. The shape for the message is
/// only formatted on error: indexing is on the per-sample path of Lua controllers.
lua_Integer checkIndex(lua_State* L, int idx, lua_Integer size, const char* what,
                       const MatrixData* d, bool asVector) {
  int isnum = 0;
  lua_Integer i = lua_tointegerx(L, idx, &isnum);
  if (isnum && i >= 1 && i <= size) return i - 1;
  if (!isnum || lua_type(L, idx) != LUA_TNUMBER)
    throw LuaError(cat(what, " index must be an integer, got ",
                       lua_type(L, idx) == LUA_TNUMBER ? formatNumber(lua_tonumber(L, idx))
                                                      : typeName(L, idx)));
  std::string shape = asVector ? cat("vector(", d->rows, ")") : cat("matrix ", d->rows, "x", d->cols);
  throw LuaError(cat(what, " index ", i, " out of range for ", shape, " (valid: 1 to ", size, ")"));
}

[[noreturn]] void unknownField(lua_State* L, int keyIdx, const char* type) {
  std::string key = lua_type(L, keyIdx) == LUA_TSTRING ? lua_tostring(L, keyIdx) : typeName(L, keyIdx);
  std::vector<std::string> names;
  lua_pushnil(L);
  while (lua_next(L, lua_upvalueindex(1))) {
    lua_pop(L, 1);
    if (lua_type(L, -1) == LUA_TSTRING) names.push_back(lua_tostring(L, -1));
  }
  std::sort(names.begin(), names.end());
  // A hint only for keys of a name's length: the edit distance costs |key| * |name| steps.
  std::string hint = key.size() <= 64 ? closestMatch(key, names) : "";
  if (key.size() > 64) key = key.substr(0, 64) + "...";
  throw LuaError(cat(type, " has no field '", key, "'",
                     hint.empty() ? "" : "; did you mean '" + hint + "'?", " (methods: ",
                     joinNames(names), ")"));
}

int indexVector(lua_State* L) {  // upvalue 1: the methods table
  auto* d = static_cast<MatrixData*>(selfOf(L, kVectorType));
  if (lua_type(L, 2) == LUA_TSTRING) {
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
    unknownField(L, 2, "vector");
  }
  if (pastTheEndForIpairs(L, 2, d->rows)) return lua_pushnil(L), 1;
  lua_Integer i = checkIndex(L, 2, d->rows, "vector", d, true);
  lua_pushnumber(L, d->data()[i]);
  return 1;
}

int newindexVector(lua_State* L) {
  auto* d = static_cast<MatrixData*>(selfOf(L, kVectorType));
  lua_Integer i = checkIndex(L, 2, d->rows, "vector", d, true);
  if (lua_type(L, 3) != LUA_TNUMBER)
    throw LuaError(cat("vector element must be a number, got ", typeName(L, 3)));
  d->data()[i] = lua_tonumber(L, 3);
  return 0;
}

int indexMatrix(lua_State* L) {  // upvalue 1: the methods table
  auto* d = static_cast<MatrixData*>(selfOf(L, kMatrixType));
  if (lua_type(L, 2) == LUA_TSTRING) {
    const char* key = lua_tostring(L, 2);
    if (!std::strcmp(key, "rows")) return lua_pushinteger(L, d->rows), 1;
    if (!std::strcmp(key, "cols")) return lua_pushinteger(L, d->cols), 1;
    lua_pushvalue(L, 2);
    if (lua_rawget(L, lua_upvalueindex(1)) != LUA_TNIL) return 1;
    unknownField(L, 2, "matrix");
  }
  if (pastTheEndForIpairs(L, 2, d->rows)) return lua_pushnil(L), 1;
  lua_Integer i = checkIndex(L, 2, d->rows, "row", d, false);
  auto* view = newUserdata<RowView>(L, kRowType, 1, RowView{d, i});
  (void)view;
  lua_pushvalue(L, 1);
  lua_setiuservalue(L, -2, 1);
  return 1;
}

int newindexMatrix(lua_State* L) {
  auto* d = static_cast<MatrixData*>(selfOf(L, kMatrixType));
  lua_Integer i = checkIndex(L, 2, d->rows, "row", d, false);
  Vec row;
  std::string error;
  if (!toVector(L, 3, row, error)) throw LuaError("matrix row assignment: " + error);
  if (row.size() != d->cols)
    throw LuaError(cat("matrix row assignment: row has ", row.size(), " entries, the matrix has ",
                       d->cols, " columns"));
  d->map().row(i) = row.transpose();
  return 0;
}

int indexRow(lua_State* L) {
  auto* v = static_cast<RowView*>(selfOf(L, kRowType));
  if (pastTheEndForIpairs(L, 2, v->m->cols)) return lua_pushnil(L), 1;
  lua_Integer j = checkIndex(L, 2, v->m->cols, "column", v->m, false);
  lua_pushnumber(L, v->m->map()(v->row, j));
  return 1;
}

int newindexRow(lua_State* L) {
  auto* v = static_cast<RowView*>(selfOf(L, kRowType));
  lua_Integer j = checkIndex(L, 2, v->m->cols, "column", v->m, false);
  if (lua_type(L, 3) != LUA_TNUMBER)
    throw LuaError(cat("matrix element must be a number, got ", typeName(L, 3)));
  v->m->map()(v->row, j) = lua_tonumber(L, 3);
  return 0;
}

int lengthRow(lua_State* L) {
  lua_pushinteger(L, static_cast<RowView*>(selfOf(L, kRowType))->m->cols);
  return 1;
}

int tostringRow(lua_State* L) {
  auto* v = static_cast<RowView*>(selfOf(L, kRowType));
  chargeEntries(L, double(v->m->cols));  // the whole row is copied, though a long one prints cut
  Mat r = v->m->map().row(v->row).transpose();
  std::string s = cat("row ", v->row + 1, " of a matrix: ", formatMatrix(r, true).substr(3));
  lua_pushlstring(L, s.data(), s.size());
  return 1;
}

// ---- Methods (self is argument 1) ------------------------------------------------------------

MatrixData* selfVector(lua_State* L) {
  auto* d = testVector(L, 1);
  if (!d) typeError(L, 1, "vector");
  return d;
}

MatrixData* selfMatrix(lua_State* L) {
  auto* d = testMatrix(L, 1);
  if (!d) typeError(L, 1, "matrix");
  return d;
}

/// Either kind, for methods both have.
MatrixData* selfAny(lua_State* L, bool* asVector = nullptr) {
  MatrixData* d = testVector(L, 1);
  if (asVector) *asVector = d != nullptr;
  if (!d) d = testMatrix(L, 1);
  if (!d) typeError(L, 1, "vector or matrix");
  return d;
}

int pushCopy(lua_State* L, const Eigen::Ref<const Mat>& m, bool asVector) {
  MatrixData* r = newResult(L, m.rows(), m.cols(), asVector);
  r->map() = m;
  return 1;
}

int mSize(lua_State* L) {
  bool v = false;
  MatrixData* d = selfAny(L, &v);
  lua_pushinteger(L, d->rows);
  if (v) return 1;
  lua_pushinteger(L, d->cols);
  return 2;
}

int mCopy(lua_State* L) {
  bool v = false;
  MatrixData* d = selfAny(L, &v);
  return pushCopy(L, d->map(), v);
}

int mTranspose(lua_State* L) {
  MatrixData* d = selfAny(L);
  MatrixData* r = newMatrix(L, d->cols, d->rows);
  r->map() = d->map().transpose();
  return 1;
}

int mToTable(lua_State* L) {
  bool v = false;
  MatrixData* d = selfAny(L, &v);
  lua_createtable(L, int(d->rows), 0);
  for (lua_Integer i = 0; i < d->rows; ++i) {
    if (v) {
      lua_pushnumber(L, d->data()[i]);
    } else {
      lua_createtable(L, int(d->cols), 0);
      for (lua_Integer j = 0; j < d->cols; ++j) {
        lua_pushnumber(L, d->map()(i, j));
        lua_rawseti(L, -2, j + 1);
      }
    }
    lua_rawseti(L, -2, i + 1);
  }
  return 1;
}

/// Optional norm order: 2 (default), 1, or math.huge; "fro" for matrices (the default there).
int mNorm(lua_State* L) {
  bool v = false;
  MatrixData* d = selfAny(L, &v);
  auto m = d->map();
  chargeEntries(L, double(m.size()));
  double r = 0;
  if (lua_isnoneornil(L, 2) || (lua_type(L, 2) == LUA_TSTRING && !std::strcmp(lua_tostring(L, 2), "fro"))) {
    r = m.norm();  // Euclidean for vectors, Frobenius for matrices
  } else {
    double p = checkNumber(L, 2);
    if (p == 1) {
      r = v || !m.size() ? m.cwiseAbs().sum() : m.cwiseAbs().colwise().sum().maxCoeff();
    } else if (p == 2) {
      r = v ? m.norm() : (m.size() ? Eigen::JacobiSVD<Mat>(m).singularValues()(0) : 0.0);
    } else if (std::isinf(p) && p > 0) {
      r = m.size() ? (v ? m.cwiseAbs().maxCoeff() : m.cwiseAbs().rowwise().sum().maxCoeff()) : 0.0;
    } else {
      throw ArgError(2, cat("norm order must be 1, 2, math.huge", v ? "" : " or 'fro'", ", got ",
                            formatNumber(p)));
    }
  }
  lua_pushnumber(L, r);
  return 1;
}

int vSquaredNorm(lua_State* L) {
  MatrixData* d = selfVector(L);
  chargeEntries(L, double(d->rows));
  lua_pushnumber(L, d->vec().squaredNorm());
  return 1;
}

int vSum(lua_State* L) {
  MatrixData* d = selfAny(L);
  chargeEntries(L, double(d->rows) * double(d->cols));
  lua_pushnumber(L, d->map().sum());
  return 1;
}

int vDot(lua_State* L) {
  MatrixData* d = selfVector(L);
  Vec w = argVector(L, 2);
  chargeEntries(L, double(d->rows));
  if (w.size() != d->rows)
    throw ArgError(2, cat("size mismatch in dot: vector(", d->rows, ") and vector(", w.size(), ")"));
  lua_pushnumber(L, d->vec().dot(w));
  return 1;
}

int vCross(lua_State* L) {
  MatrixData* d = selfVector(L);
  Vec w = argVector(L, 2);
  if (d->rows != 3 || w.size() != 3)
    throw ArgError(2, cat("cross needs two 3-vectors, got vector(", d->rows, ") and vector(", w.size(), ")"));
  Vec3 r = Vec3(d->vec()).cross(Vec3(w));
  pushVector(L, r);
  return 1;
}

int mCmul(lua_State* L) {
  bool v = false;
  MatrixData* d = selfAny(L, &v);
  Mat w = v ? Mat(argVector(L, 2)) : argMatrix(L, 2);
  if (w.rows() != d->rows || w.cols() != d->cols)
    throw ArgError(2, cat("size mismatch in cmul: ", describeShape(L, 1), " and ", describeShape(L, 2)));
  MatrixData* r = newResult(L, d->rows, d->cols, v);
  r->map() = d->map().cwiseProduct(w);
  return 1;
}

int vNormalized(lua_State* L) {
  MatrixData* d = selfVector(L);
  double n = d->vec().norm();
  if (n == 0) throw LuaError("cannot normalize a zero vector");
  return pushCopy(L, d->map() / n, true);
}

int vSub(lua_State* L) {  // v:sub(i, j), inclusive and 1-based like string.sub
  MatrixData* d = selfVector(L);
  lua_Integer i = checkInteger(L, 2), j = lua_isnoneornil(L, 3) ? d->rows : checkInteger(L, 3);
  if (i < 1 || j > d->rows || i > j + 1)
    throw ArgError(2, cat("range ", i, " to ", j, " is outside vector(", d->rows, ")"));
  return pushCopy(L, d->map().middleRows(i - 1, j - i + 1), true);
}

/// Decompositions of a matrix with no entries are errors (Eigen's are undefined there).
MatrixData* selfNonEmpty(lua_State* L, const char* what) {
  MatrixData* d = selfMatrix(L);
  if (d->rows == 0 || d->cols == 0) throw LuaError(cat(what, " of an empty matrix (", d->rows, "x", d->cols, ")"));
  return d;
}

int mDet(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "det");
  if (d->rows != d->cols) throw LuaError(cat("det needs a square matrix, got ", d->rows, "x", d->cols));
  lua_pushnumber(L, d->map().determinant());
  return 1;
}

int mTrace(lua_State* L) {
  MatrixData* d = selfMatrix(L);
  if (d->rows != d->cols) throw LuaError(cat("trace needs a square matrix, got ", d->rows, "x", d->cols));
  lua_pushnumber(L, d->map().trace());
  return 1;
}

int mInverse(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "inverse");
  if (d->rows != d->cols)
    throw LuaError(cat("inverse needs a square matrix, got ", d->rows, "x", d->cols, " (use pinv)"));
  Eigen::FullPivLU<Mat> lu(d->map());
  if (!lu.isInvertible())
    throw LuaError(cat("matrix is singular (rank ", lu.rank(), " of ", d->rows,
                       "): it has no inverse (use pinv)"));
  return pushCopy(L, lu.inverse(), false);
}

/// A x = b: an exact solve for square A (an error if singular), least squares otherwise.
int mSolve(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "solve");
  // b is a vector (or a table of numbers) or a matrix (or a table of rows); x has its kind.
  bool bIsVector = testVector(L, 2) != nullptr;
  if (lua_type(L, 2) == LUA_TTABLE) {
    bIsVector = lua_rawgeti(L, 2, 1) == LUA_TNUMBER;
    lua_pop(L, 1);
  }
  Mat b = bIsVector ? Mat(argVector(L, 2)) : argMatrix(L, 2);
  if (b.rows() != d->rows)
    throw ArgError(2, cat("size mismatch: matrix ", d->rows, "x", d->cols, " against right-hand side with ",
                          b.rows(), " rows"));
  Mat x;
  if (d->rows == d->cols) {
    Eigen::FullPivLU<Mat> lu(d->map());
    if (!lu.isInvertible())
      throw LuaError(cat("matrix is singular (rank ", lu.rank(), " of ", d->rows,
                         "): A x = b has no unique solution (use pinv)"));
    x = lu.solve(b);
  } else {
    x = d->map().colPivHouseholderQr().solve(b);
  }
  return pushCopy(L, x, bIsVector);
}

/// A+ = V diag(1/sigma_i for sigma_i > tol, else 0) U^T. Default tol = eps max(r, c) sigma_max.
int mPinv(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "pinv");
  Eigen::JacobiSVD<Mat> svd(d->map(), Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Vec& s = svd.singularValues();
  double tol = 0;
  if (lua_isnoneornil(L, 2)) {
    tol = std::numeric_limits<double>::epsilon() * double(std::max(d->rows, d->cols)) *
          (s.size() ? s(0) : 0.0);
  } else {
    tol = checkNumber(L, 2);
    if (!(tol >= 0)) throw ArgError(2, "tolerance must be >= 0, got " + formatNumber(tol));
  }
  Vec sInv = Vec::Zero(s.size());
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > tol) sInv(i) = 1.0 / s(i);
  return pushCopy(L, svd.matrixV() * sInv.asDiagonal() * svd.matrixU().transpose(), false);
}

/// U, S, V with A = U diag(S) V^T, thin: k = min(rows, cols) singular values, descending.
int mSvd(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "svd");
  Eigen::JacobiSVD<Mat> svd(d->map(), Eigen::ComputeThinU | Eigen::ComputeThinV);
  pushCopy(L, svd.matrixU(), false);
  pushCopy(L, svd.singularValues(), true);
  pushCopy(L, svd.matrixV(), false);
  return 3;
}

int mRank(lua_State* L) {
  MatrixData* d = selfNonEmpty(L, "rank");
  Eigen::JacobiSVD<Mat> svd(d->map());
  const Vec& s = svd.singularValues();
  double tol = lua_isnoneornil(L, 2) ? std::numeric_limits<double>::epsilon() *
                                           double(std::max(d->rows, d->cols)) * (s.size() ? s(0) : 0.0)
                                     : checkNumber(L, 2);
  lua_pushinteger(L, (s.array() > tol).count());
  return 1;
}

int mRow(lua_State* L) {
  MatrixData* d = selfMatrix(L);
  lua_Integer i = checkIndex(L, 2, d->rows, "row", d, false);
  return pushCopy(L, d->map().row(i).transpose(), true);
}

int mCol(lua_State* L) {
  MatrixData* d = selfMatrix(L);
  lua_Integer j = checkIndex(L, 2, d->cols, "column", d, false);
  return pushCopy(L, d->map().col(j), true);
}

int mGet(lua_State* L) {
  MatrixData* d = selfMatrix(L);
  lua_Integer i = checkIndex(L, 2, d->rows, "row", d, false), j = checkIndex(L, 3, d->cols, "column", d, false);
  lua_pushnumber(L, d->map()(i, j));
  return 1;
}

int mSet(lua_State* L) {
  MatrixData* d = selfMatrix(L);
  lua_Integer i = checkIndex(L, 2, d->rows, "row", d, false), j = checkIndex(L, 3, d->cols, "column", d, false);
  d->map()(i, j) = checkNumber(L, 4);
  return 0;
}

// ---- Constructors ----------------------------------------------------------------------------

/// Errors of vec(...) / mat(...), called through __call, name the user's argument number.
[[noreturn]] void constructorError(const char* fn, int arg, const std::string& msg) {
  throw LuaError(cat("bad argument #", arg, " to '", fn, "' (", msg, ")"));
}

lua_Integer sizeArg(lua_State* L, int idx, const char* fn, int arg) {
  if (lua_type(L, idx) != LUA_TNUMBER || !lua_isinteger(L, idx))
    constructorError(fn, arg, "size must be an integer, got " + describeShape(L, idx));
  lua_Integer n = lua_tointeger(L, idx);
  if (n < 0 || n > 100000000) constructorError(fn, arg, cat("size must be >= 0, got ", n));
  return n;
}

int vecCall(lua_State* L) {  // vec(t) with the vec table as argument 1
  if (lua_type(L, 2) == LUA_TNUMBER) {
    newVector(L, sizeArg(L, 2, "vec", 1))->vec().setZero();
    return 1;
  }
  Vec v;
  std::string error;
  if (!toVector(L, 2, v, error))
    constructorError("vec", 1, lua_isnone(L, 2) ? "table of numbers expected, got no value" : error);
  pushVector(L, v);
  return 1;
}

int matCall(lua_State* L) {
  if (lua_type(L, 2) == LUA_TNUMBER) {
    lua_Integer r = sizeArg(L, 2, "mat", 1), c = lua_isnoneornil(L, 3) ? r : sizeArg(L, 3, "mat", 2);
    newMatrix(L, r, c)->map().setZero();
    return 1;
  }
  Mat m;
  std::string error;
  if (!toMatrix(L, 2, m, error))
    constructorError("mat", 1, lua_isnone(L, 2) ? "table of rows expected, got no value" : error);
  pushMatrix(L, m);
  return 1;
}

lua_Integer plainSize(lua_State* L, int idx) {
  lua_Integer n = checkInteger(L, idx);
  if (n < 0 || n > 100000000) throw ArgError(idx, cat("size must be >= 0, got ", n));
  return n;
}

int vecZeros(lua_State* L) { return newVector(L, plainSize(L, 1))->vec().setZero(), 1; }
int vecOnes(lua_State* L) { return newVector(L, plainSize(L, 1))->vec().setOnes(), 1; }
int vecUnit(lua_State* L) {  // vec.unit(n, i): the i-th column of the identity
  lua_Integer n = plainSize(L, 1), i = checkInteger(L, 2);
  if (i < 1 || i > n) throw ArgError(2, cat("index ", i, " out of range 1 to ", n));
  MatrixData* d = newVector(L, n);
  d->vec().setZero();
  d->data()[i - 1] = 1;
  return 1;
}
int vecIs(lua_State* L) { return lua_pushboolean(L, testVector(L, 1) != nullptr), 1; }

int matZeros(lua_State* L) {
  lua_Integer r = plainSize(L, 1), c = lua_isnoneornil(L, 2) ? r : plainSize(L, 2);
  newMatrix(L, r, c)->map().setZero();
  return 1;
}
int matOnes(lua_State* L) {
  lua_Integer r = plainSize(L, 1), c = lua_isnoneornil(L, 2) ? r : plainSize(L, 2);
  newMatrix(L, r, c)->map().setOnes();
  return 1;
}
int matIdentity(lua_State* L) {
  lua_Integer n = plainSize(L, 1);
  newMatrix(L, n, n)->map().setIdentity();
  return 1;
}
int matDiag(lua_State* L) {
  Vec v = argVector(L, 1);
  // The n x n result is allocated by Lua first (its allocator may refuse: a sandbox's memory
  // limit), never as a C++ temporary of n^2 entries.
  MatrixData* d = newMatrix(L, v.size(), v.size());
  d->map().setZero();
  d->map().diagonal() = v;
  return 1;
}
int matIs(lua_State* L) { return lua_pushboolean(L, testMatrix(L, 1) != nullptr), 1; }

const luaL_Reg kVectorMethods[] = {
    {"size", wrap<mSize>},           {"norm", wrap<mNorm>},       {"squared_norm", wrap<vSquaredNorm>},
    {"dot", wrap<vDot>},             {"cross", wrap<vCross>},     {"transpose", wrap<mTranspose>},
    {"cmul", wrap<mCmul>},           {"sum", wrap<vSum>},         {"normalized", wrap<vNormalized>},
    {"sub", wrap<vSub>},             {"totable", wrap<mToTable>}, {"copy", wrap<mCopy>},
    {nullptr, nullptr}};

const luaL_Reg kMatrixMethods[] = {
    {"size", wrap<mSize>},       {"transpose", wrap<mTranspose>}, {"inverse", wrap<mInverse>},
    {"solve", wrap<mSolve>},     {"pinv", wrap<mPinv>},           {"svd", wrap<mSvd>},
    {"norm", wrap<mNorm>},       {"det", wrap<mDet>},             {"trace", wrap<mTrace>},
    {"rank", wrap<mRank>},       {"row", wrap<mRow>},             {"col", wrap<mCol>},
    {"get", wrap<mGet>},         {"set", wrap<mSet>},             {"cmul", wrap<mCmul>},
    {"sum", wrap<vSum>},         {"totable", wrap<mToTable>},     {"copy", wrap<mCopy>},
    {nullptr, nullptr}};

void setArithmetic(lua_State* L) {
  const luaL_Reg ops[] = {{"__add", wrap<addOrSubtract<false>>},
                          {"__sub", wrap<addOrSubtract<true>>},
                          {"__mul", wrap<multiply>},
                          {"__div", wrap<divide>},
                          {"__unm", wrap<unaryMinus>},
                          {"__eq", wrap<equal>},
                          {"__len", wrap<lengthOf>},
                          {nullptr, nullptr}};
  setFunctions(L, ops);
}

void makeMethodsTable(lua_State* L, const luaL_Reg* methods) {
  lua_newtable(L);
  setFunctions(L, methods);
}

}  // namespace

int registerMatrices(lua_State* L) {
  // Vector
  newMetatable(L, kVectorType);
  setArithmetic(L);
  lua_pushcfunction(L, wrap<tostringVector>);
  lua_setfield(L, -2, "__tostring");
  makeMethodsTable(L, kVectorMethods);
  lua_pushcclosure(L, wrap<indexVector>, 1);
  lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<newindexVector>);
  lua_setfield(L, -2, "__newindex");
  lua_pop(L, 1);

  // Matrix
  newMetatable(L, kMatrixType);
  setArithmetic(L);
  lua_pushcfunction(L, wrap<tostringMatrix>);
  lua_setfield(L, -2, "__tostring");
  makeMethodsTable(L, kMatrixMethods);
  lua_pushcclosure(L, wrap<indexMatrix>, 1);
  lua_setfield(L, -2, "__index");
  lua_pushcfunction(L, wrap<newindexMatrix>);
  lua_setfield(L, -2, "__newindex");
  lua_pop(L, 1);

  // Row view
  newMetatable(L, kRowType);
  const luaL_Reg rowOps[] = {{"__index", wrap<indexRow>},
                             {"__newindex", wrap<newindexRow>},
                             {"__len", wrap<lengthRow>},
                             {"__tostring", wrap<tostringRow>},
                             {nullptr, nullptr}};
  setFunctions(L, rowOps);
  lua_pop(L, 1);

  // Globals vec and mat: callable tables of constructors.
  lua_newtable(L);
  const luaL_Reg vecFns[] = {{"zeros", wrap<vecZeros>}, {"ones", wrap<vecOnes>},
                             {"unit", wrap<vecUnit>},   {"is_vector", vecIs},
                             {nullptr, nullptr}};
  setFunctions(L, vecFns);
  lua_newtable(L);
  lua_pushcfunction(L, wrap<vecCall>);
  lua_setfield(L, -2, "__call");
  lua_setmetatable(L, -2);
  lua_setglobal(L, "vec");

  lua_newtable(L);
  const luaL_Reg matFns[] = {{"zeros", wrap<matZeros>},       {"ones", wrap<matOnes>},
                             {"identity", wrap<matIdentity>}, {"diag", wrap<matDiag>},
                             {"is_matrix", matIs},            {nullptr, nullptr}};
  setFunctions(L, matFns);
  lua_newtable(L);
  lua_pushcfunction(L, wrap<matCall>);
  lua_setfield(L, -2, "__call");
  lua_setmetatable(L, -2);
  lua_setglobal(L, "mat");
  return 0;
}

int openMatrices(lua_State* L) {
  registerMatrices(L);
  // A control context copied into this state (copyValue) needs its metatable here; no global.
  registerContext(L);
  return 0;
}

}  // namespace osclab::lua
