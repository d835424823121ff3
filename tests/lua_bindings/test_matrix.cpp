// Vectors and matrices in Lua, checked against identities that hold for any matrix (A A^-1 = I,
// A = U S V^T, the Penrose conditions) and against sums written out in Lua itself.
#include <catch2/catch.hpp>

#include "lua_fixture.hpp"
#include "support/matchers.hpp"

using osclab::Mat;
using osclab::Vec;
using osclab::test::LuaFixture;
using osclab::test::WithinAbsMatrix;
using Catch::Matchers::Contains;
using Catch::Matchers::StartsWith;
using Catch::Matchers::WithinAbs;
using osclab::Vec3;

TEST_CASE("vec and mat construct from tables, index from 1, and convert back", "[lua][matrix]") {
  LuaFixture lua;
  lua.run("v = vec{1, 2, 3}; m = mat{{1, 2, 3}, {4, 5, 6}}");
  CHECK_THAT(Mat(lua.vector("v")), WithinAbsMatrix(Vec3(1, 2, 3), 0));
  Mat expected(2, 3);
  expected << 1, 2, 3, 4, 5, 6;
  CHECK_THAT(lua.matrix("m"), WithinAbsMatrix(expected, 0));
  CHECK(lua.number("#v") == 3);
  CHECK(lua.number("v[3]") == 3);
  CHECK(lua.number("m[2][3]") == 6);
  CHECK(lua.number("m:get(2, 1)") == 4);
  CHECK(lua.number("m.rows * 10 + m.cols") == 23);
  lua.run("m[1][2] = 20; v[1] = -1; m[2] = {7, 8, 9}");
  CHECK(lua.number("m[1][2]") == 20);
  CHECK(lua.number("m[2][1]") == 7);
  CHECK(lua.number("v[1]") == -1);
  CHECK(lua.boolean("v:totable()[2] == 2 and #m:totable() == 2 and m:totable()[2][3] == 9"));
  CHECK(lua.boolean("vec.zeros(3) == vec{0, 0, 0} and vec.ones(2) == vec{1, 1} and vec.unit(3, 2) == vec{0, 1, 0}"));
  CHECK(lua.boolean("mat.identity(2) == mat{{1, 0}, {0, 1}} and mat.diag{2, 3} == mat{{2, 0}, {0, 3}}"));
  CHECK(lua.boolean("vec(2) == vec{0, 0} and mat(2, 3) == mat.zeros(2, 3) and vec(v) == v"));
  // A copy is independent of the original.
  CHECK(lua.boolean("(function() local c = v:copy(); c[1] = 99; return v[1] == -1 end)()"));
}

TEST_CASE("arithmetic follows linear algebra, vectors are columns", "[lua][matrix]") {
  LuaFixture lua;
  Mat A = Mat::Random(3, 3), B = Mat::Random(3, 3), C = Mat::Random(3, 2);
  Vec x = Vec::Random(3), y = Vec::Random(3);
  lua.setMatrix("A", A), lua.setMatrix("B", B), lua.setMatrix("C", C);
  lua.setVector("x", x), lua.setVector("y", y);
  // References written out element by element (no Eigen products on this side).
  auto product = [](const Mat& P, const Mat& Q) {
    Mat R = Mat::Zero(P.rows(), Q.cols());
    for (int i = 0; i < P.rows(); ++i)
      for (int j = 0; j < Q.cols(); ++j)
        for (int k = 0; k < P.cols(); ++k) R(i, j) += P(i, k) * Q(k, j);
    return R;
  };
  CHECK_THAT(lua.matrix("A + B"), WithinAbsMatrix(A + B, 1e-15));
  CHECK_THAT(lua.matrix("A - B"), WithinAbsMatrix(A - B, 1e-15));
  CHECK_THAT(lua.matrix("A * B"), WithinAbsMatrix(product(A, B), 1e-14));
  CHECK_THAT(lua.matrix("A * C"), WithinAbsMatrix(product(A, C), 1e-14));
  CHECK_THAT(Mat(lua.vector("A * x")), WithinAbsMatrix(product(A, x), 1e-14));
  CHECK_THAT(Mat(lua.vector("2 * x - y / 4")), WithinAbsMatrix(2 * x - y / 4, 1e-15));
  CHECK_THAT(lua.matrix("-A * 3"), WithinAbsMatrix(-3 * A, 1e-15));
  CHECK_THAT(Mat(lua.vector("-x")), WithinAbsMatrix(-x, 0));
  CHECK_THAT(lua.matrix("A + 1"), WithinAbsMatrix(A.array() + 1, 1e-15));
  CHECK_THAT(lua.matrix("A:transpose()"), WithinAbsMatrix(A.transpose(), 0));
  CHECK_THAT(lua.matrix("x * y:transpose()"), WithinAbsMatrix(product(x, y.transpose()), 1e-15));
  CHECK_THAT(lua.matrix("x:transpose()"), WithinAbsMatrix(x.transpose(), 0));
  CHECK_THAT(Mat(lua.vector("x:cmul(y)")), WithinAbsMatrix(x.cwiseProduct(y), 0));
  CHECK(lua.boolean("vec.is_vector(A * x) and mat.is_matrix(x:transpose()) and not vec.is_vector(A)"));
  double dot = x(0) * y(0) + x(1) * y(1) + x(2) * y(2);
  CHECK_THAT(lua.number("x:dot(y)"), WithinAbs(dot, 1e-15));
  CHECK_THAT(lua.number("x:norm()"), WithinAbs(std::sqrt(x(0) * x(0) + x(1) * x(1) + x(2) * x(2)), 1e-15));
  CHECK_THAT(lua.number("x:norm(1)"), WithinAbs(x.cwiseAbs().sum(), 1e-15));
  CHECK_THAT(lua.number("x:norm(math.huge)"), WithinAbs(x.cwiseAbs().maxCoeff(), 0));
  CHECK_THAT(lua.number("(function() local s = 0; for i = 1, 3 do for j = 1, 3 do s = s + A[i][j]^2 end end "
                        "return math.sqrt(s) - A:norm() end)()"),
             WithinAbs(0, 1e-15));
  CHECK_THAT(Mat(lua.vector("vec{1, 0, 0}:cross(vec{0, 1, 0})")), WithinAbsMatrix(Vec3(0, 0, 1), 0));
}

TEST_CASE("inverse, solve, det, pinv and svd satisfy their defining identities", "[lua][matrix]") {
  LuaFixture lua;
  Mat A = Mat::Random(4, 4) + 4 * Mat::Identity(4, 4);  // well conditioned
  Mat W = Mat::Random(3, 5);                           // wide, full row rank
  lua.setMatrix("A", A), lua.setMatrix("W", W);
  lua.setVector("b", Vec::Random(4));
  CHECK_THAT(lua.matrix("A * A:inverse()"), WithinAbsMatrix(Mat::Identity(4, 4), 1e-14));
  CHECK_THAT(Mat(lua.vector("A * A:solve(b) - b")), WithinAbsMatrix(Vec::Zero(4), 1e-14));
  CHECK_THAT(lua.matrix("A * A:solve(mat.identity(4))"), WithinAbsMatrix(Mat::Identity(4, 4), 1e-14));
  // det of a triangular matrix is the product of its diagonal; det(AB) = det A det B.
  CHECK_THAT(lua.number("mat{{2, 5, 1}, {0, 3, 7}, {0, 0, -4}}:det()"), WithinAbs(-24, 1e-13));
  CHECK_THAT(lua.number("(A * A):det() - A:det()^2"), WithinAbs(0, 1e-10 * A.determinant() * A.determinant()));
  CHECK_THAT(lua.number("mat{{1, 2}, {3, 4}}:trace()"), WithinAbs(5, 0));
  // Penrose conditions: W W+ W = W, W+ W W+ = W+, (W W+)^T = W W+, (W+ W)^T = W+ W.
  lua.run("P = W:pinv()");
  CHECK_THAT(lua.matrix("W * P * W"), WithinAbsMatrix(W, 1e-13));
  CHECK_THAT(lua.matrix("P * W * P - P"), WithinAbsMatrix(Mat::Zero(5, 3), 1e-13));
  CHECK_THAT(lua.matrix("(W * P):transpose() - W * P"), WithinAbsMatrix(Mat::Zero(3, 3), 1e-13));
  CHECK_THAT(lua.matrix("(P * W):transpose() - P * W"), WithinAbsMatrix(Mat::Zero(5, 5), 1e-13));
  CHECK_THAT(lua.matrix("W * P"), WithinAbsMatrix(Mat::Identity(3, 3), 1e-13));
  // SVD: W = U diag(S) V^T with orthonormal columns and descending singular values.
  lua.run("U, S, V = W:svd()");
  CHECK_THAT(lua.matrix("U * mat.diag(S) * V:transpose()"), WithinAbsMatrix(W, 1e-13));
  CHECK_THAT(lua.matrix("U:transpose() * U"), WithinAbsMatrix(Mat::Identity(3, 3), 1e-13));
  CHECK_THAT(lua.matrix("V:transpose() * V"), WithinAbsMatrix(Mat::Identity(3, 3), 1e-13));
  CHECK(lua.boolean("S[1] >= S[2] and S[2] >= S[3] and S[3] > 0 and #S == 3"));
  CHECK_THAT(lua.number("W:norm(2) - S[1]"), WithinAbs(0, 1e-14));
  // A tolerance drops small singular values: the singular pose J = [[0, 0], [2, 1]] of the notes.
  lua.run("J = mat{{0, 0}, {2, 1}}; Jp = J:pinv(1e-9)");
  CHECK_THAT(lua.matrix("J * Jp * J"), WithinAbsMatrix((Mat(2, 2) << 0, 0, 2, 1).finished(), 1e-15));
  CHECK(lua.number("J:rank()") == 1);
  // With a tolerance above the one non-zero singular value (sqrt 5), the pseudo-inverse is zero.
  CHECK_THAT(lua.matrix("J:pinv(3)"), WithinAbsMatrix(Mat::Zero(2, 2), 0));
  // Least squares for a tall matrix: the residual is orthogonal to the columns.
  lua.run("T = W:transpose(); c = vec{1, 2, 3, 4, 5}; z = T:solve(c)");
  CHECK_THAT(Mat(lua.vector("W * (T * z - c)")), WithinAbsMatrix(Vec::Zero(3), 1e-13));
}

TEST_CASE("tostring prints like a matrix", "[lua][matrix]") {
  LuaFixture lua;
  CHECK(lua.string("tostring(vec{1, 2.5, -3})") == "vec{ 1, 2.5, -3 }");
  CHECK(lua.string("tostring(mat{{1, 2}, {30, -4}})") == "mat{ {  1,  2 },\n     { 30, -4 } }");
  CHECK(lua.string("tostring(vec{0/0, 1/0, -0.0})") == "vec{ nan, inf, 0 }");
  // What tostring prints is Lua that builds the same matrix (up to 6 significant digits).
  CHECK(lua.boolean("load('return ' .. tostring(mat{{1, 2}, {3, 4}}))() == mat{{1, 2}, {3, 4}}"));
}

TEST_CASE("size mismatches and bad indices are errors naming the sizes", "[lua][matrix][errors]") {
  LuaFixture lua;
  lua.run("v = vec{1, 2, 3}; m = mat{{1, 2}, {3, 4}}");
  CHECK_THROWS_WITH(lua.run("return v + vec{1, 2}"), "snippet:1: size mismatch in vector(3) + vector(2)");
  CHECK_THROWS_WITH(lua.run("return m - mat{{1, 2, 3}}"), "snippet:1: size mismatch in matrix 2x2 - matrix 1x3");
  CHECK_THROWS_WITH(lua.run("return m * v"),
                    "snippet:1: size mismatch in matrix 2x2 * vector(3): 2 columns against 3 rows");
  CHECK_THROWS_WITH(lua.run("return v * v"), StartsWith("snippet:1: cannot multiply vector(3) by vector(3): use v:dot(w)"));
  CHECK_THROWS_WITH(lua.run("return v / v"), Contains("only division by a number is defined"));
  CHECK_THROWS_WITH(lua.run("return v + {1, 2, 3}"),
                    "snippet:1: attempt to add a table (the right operand of vector(3) + table: make it a vector "
                    "with vec{...} or a matrix with mat{...})");
  // A nil operand: Lua gives a metamethod no variable name, so the side and the shapes, at the
  // student's line.
  CHECK_THROWS_WITH(lua.run("local lambda\nreturn v * 2 +\n  lambda"),
                    "snippet:2: attempt to add a nil value (the right operand of vector(3) + nil: a variable or "
                    "field that is not set?)");
  CHECK_THROWS_WITH(lua.run("local ctx = {}\nreturn ctx.Cx - m"),
                    "snippet:2: attempt to subtract a nil value (the left operand of nil - matrix 2x2: a variable or "
                    "field that is not set?)");
  CHECK_THROWS_WITH(lua.run("return m * 'x'"), "snippet:1: attempt to multiply a string (the right operand of matrix 2x2 * string)");
  CHECK_THROWS_WITH(lua.run("return v[4]"), "snippet:1: vector index 4 out of range for vector(3) (valid: 1 to 3)");
  CHECK_THROWS_WITH(lua.run("return v[0]"), "snippet:1: vector index 0 out of range for vector(3) (valid: 1 to 3)");
  CHECK_THROWS_WITH(lua.run("return v[1.5]"), "snippet:1: vector index must be an integer, got 1.5");
  CHECK_THROWS_WITH(lua.run("return m[3]"), "snippet:1: row index 3 out of range for matrix 2x2 (valid: 1 to 2)");
  CHECK_THROWS_WITH(lua.run("return m[1][5]"), "snippet:1: column index 5 out of range for matrix 2x2 (valid: 1 to 2)");
  CHECK_THROWS_WITH(lua.run("v[1] = 'a'"), "snippet:1: vector element must be a number, got string");
  CHECK_THROWS_WITH(lua.run("return v.nrom"), StartsWith("snippet:1: vector has no field 'nrom'; did you mean 'norm'?"));
  CHECK_THROWS_WITH(lua.run("return v:dot(vec{1})"),
                    "snippet:1: bad argument #1 to 'dot' (size mismatch in dot: vector(3) and vector(1))");
  CHECK_THROWS_WITH(lua.run("return vec{1, 'a'}"), "snippet:1: bad argument #1 to 'vec' (element 2 must be a number, got string)");
  CHECK_THROWS_WITH(lua.run("return mat{{1, 2}, {3}}"), "snippet:1: bad argument #1 to 'mat' (row 2 has 1 entries, row 1 has 2)");
  CHECK_THROWS_WITH(lua.run("return mat{{1, 1}, {1, 1}}:inverse()"),
                    "snippet:1: matrix is singular (rank 1 of 2): it has no inverse (use pinv)");
  CHECK_THROWS_WITH(lua.run("return mat{{1, 2, 3}}:inverse()"),
                    "snippet:1: inverse needs a square matrix, got 1x3 (use pinv)");
  CHECK_THROWS_WITH(lua.run("return m:solve(vec{1, 2, 3})"),
                    "snippet:1: bad argument #1 to 'solve' (size mismatch: matrix 2x2 against right-hand side with 3 rows)");
  CHECK_THROWS_WITH(lua.run("return mat{{1, 2, 3}}:det()"), "snippet:1: det needs a square matrix, got 1x3");
  CHECK_THROWS_WITH(lua.run("return m:pinv(-1)"), "snippet:1: bad argument #1 to 'pinv' (tolerance must be >= 0, got -1)");
}
