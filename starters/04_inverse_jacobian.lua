-- Lab 04: inverse Jacobian control and damped least squares. Handout: docs/labs/04_inverse_jacobian.md
--   cp starters/04_inverse_jacobian.lua my04.lua
--   osclab labs/04_inverse_jacobian.lua --solution my04.lua
--   osclab grade labs/04_inverse_jacobian.lua my04.lua
local M = {}

--- The damped least-squares inverse   J* = J^T (J J^T + lambda^2 I)^-1
---@param J osclab.Mat     m x n
---@param lambda number    damping [m], >= 0 (0: the plain inverse for a square, invertible J)
---@return osclab.Mat Jstar  n x m
function M.damped_inverse(J, lambda)
  -- Hints: J:transpose(), J:size() (rows, columns), mat.identity(m), and :inverse() of the
  -- m x m matrix in the brackets. The lab also calls this with an exactly singular J and lambda > 0.
  local rows, cols = J:size()
  return mat.zeros(cols, rows)
end

--- Inverse Jacobian control (lecture notes, section 4.1), with J^-1 replaced by J*:
---   tau = Kp J* (x_d - x) + Kv J* (xd_d - xdot) - Dq qd + g(q),   J* = damped_inverse(J, lambda)
---@param ctx osclab.Context  ctx.q, ctx.qd, ctx.x, ctx.xdot, ctx.x_d, ctx.xd_d, ctx.J, ctx.g;
---                           ctx.gains.kp, .kv, .joint_damping: vectors of 2; ctx.gains.lambda: a number
---@return osclab.Vec tau     joint torques [N m], a vector of 2
function M.inverse_jacobian(ctx)
  -- Hints:
  -- * Call your own M.damped_inverse(ctx.J, ctx.gains.lambda): lambda = 0 must be the plain inverse.
  -- * Joint gains act element by element on joint-space vectors: gains.kp:cmul(...).
  -- * Gravity is always compensated in this lab.
  return vec{ 0, 0 }
end

return M
