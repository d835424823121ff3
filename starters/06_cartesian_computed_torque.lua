-- Lab 06 starter: Cartesian computed torque (handout: docs/labs/06_cartesian_computed_torque.md).
-- Copy this file, fill in the three functions, and run
--   osclab labs/06_cartesian_computed_torque.lua --solution my06.lua
-- Matrices: A * B, A:transpose(), A:inverse(), A:solve(B) (= A^-1 B, for a vector or matrix B);
-- vectors: v[1], a:cmul(b) (element-wise product, for diagonal gains given as vectors).
local M = {}

--- The arm's dynamics written at the tip (square J):
---   Hx = J^-T M J^-1,  Cx = J^-T (C qd - M J^-1 Jdot qd),  Ex = J^-T g.
---@param Mq osclab.Mat   joint-space mass matrix M(q) (2 x 2)
---@param Cqd osclab.Vec  C(q, qd) qd (2)
---@param g osclab.Vec    gravity torque g(q) (2)
---@param J osclab.Mat    Jacobian (2 x 2)
---@param Jdqd osclab.Vec Jdot qd (2)
---@return table          { Hx = mat (2 x 2), Cx = vec (2), Ex = vec (2) }
function M.task_space_dynamics(Mq, Cqd, g, J, Jdqd)
  -- Hint: J^-T b is J:transpose():solve(b).
  return { Hx = mat.zeros(2, 2), Cx = vec{ 0, 0 }, Ex = vec{ 0, 0 } }
end

--- The Cartesian computed-torque law:
---   F' = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x),  F = Hx F' + Cx + Ex,  tau = J^T F.
---@param ctx osclab.Context  ctx.x, ctx.xdot, ctx.x_d, ctx.xd_d, ctx.xdd_d, ctx.M, ctx.Cqd,
---                           ctx.g, ctx.J, ctx.Jdqd, ctx.gains.kp, ctx.gains.kv (vectors of 2)
---@return osclab.Vec tau     joint torques (2)
function M.cartesian_computed_torque(ctx)
  -- Hint: call M.task_space_dynamics; use the gains you are given (the hidden checks change them).
  return vec{ 0, 0 }
end

--- Jdot qd by a central difference along the motion:
---   Jdot qd ~ (J(q + h qd) - J(q - h qd)) qd / (2 h)
---@param q osclab.Vec    joint angles (2)
---@param qd osclab.Vec   joint rates (2)
---@param h number        step [s]
---@param arm table       { l1 = ..., l2 = ... }
---@return osclab.Vec     Jdot qd (2)
function M.jdot_qd_finite_difference(q, qd, h, arm)
  -- Hint: write J(q) of the two-link arm as a local helper:
  --   J = { { -l1 s1 - l2 s12, -l2 s12 }, { l1 c1 + l2 c12, l2 c12 } },  s12 = sin(q1 + q2), ...
  -- (lab 03's handout, docs/labs/03_jacobian_transpose.md, "The two-link Jacobian").
  return vec{ 0, 0 }
end

return M
