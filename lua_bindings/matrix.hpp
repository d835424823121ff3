// Vectors and matrices as Lua userdata: the numbers live inside the userdata (column-major, as
// Eigen stores them), so creating one is a single Lua allocation with no finalizer; bound code
// sees them through Eigen::Map.
#pragma once

#include <string>

#include "lua_bindings/runtime.hpp"

namespace osclab::lua {

extern const TypeInfo kVectorType;  // "osclab.Vector", __name "vector"
extern const TypeInfo kMatrixType;  // "osclab.Matrix", __name "matrix"

struct MatrixData {
  lua_Integer rows, cols;  // a vector has cols == 1
  double* data() { return reinterpret_cast<double*>(this + 1); }
  Eigen::Map<Mat> map() { return Eigen::Map<Mat>(data(), rows, cols); }
  Eigen::Map<Vec> vec() { return Eigen::Map<Vec>(data(), rows * cols); }
};

/// A new vector / matrix userdata of the given size (entries uninitialised).
MatrixData* newVector(lua_State* L, Eigen::Index n);
MatrixData* newMatrix(lua_State* L, Eigen::Index rows, Eigen::Index cols);

MatrixData* testVector(lua_State* L, int idx);
MatrixData* testMatrix(lua_State* L, int idx);

/// Converts a vector, an n x 1 matrix or a table of numbers (a sequence) at idx; never raises.
/// On failure returns false with `error` such as "vector expected, got string" or
/// "element 3 must be a number, got string".
bool toVector(lua_State* L, int idx, Vec& out, std::string& error);
/// A matrix, a vector (n x 1) or a table of rows; never raises.
bool toMatrix(lua_State* L, int idx, Mat& out, std::string& error);

/// Throwing variants for bound functions (ArgError at `idx`).
Vec argVector(lua_State* L, int idx);
Mat argMatrix(lua_State* L, int idx);

/// "vector(3)" or "matrix 2x3": how sizes appear in messages.
std::string describeShape(lua_State* L, int idx);

/// Registers the metatables and sets globals vec and mat. Returns 0.
int registerMatrices(lua_State* L);

}  // namespace osclab::lua
