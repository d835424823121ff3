-- Lab 08 starter: redundancy and null-space posture control (handout: docs/labs/08_redundancy.md).
-- Copy this file, fill in the four functions, and run
--   osclab labs/08_redundancy.lua --solution my08.lua
-- Matrices: A * B, A:transpose(), A:inverse(), A:solve(B) (= A^-1 B), mat.identity(n),
-- A:size() (rows, columns); vectors: a:cmul(b) (element-wise product).
local M = {}

--- Task-space inertia of a (possibly redundant) arm: Lambda = (J M^-1 J^T)^-1.
---@param J osclab.Mat   task Jacobian (m x n), here 2 x 3
---@param Mq osclab.Mat  joint-space mass matrix (n x n)
---@return osclab.Mat    Lambda (m x m)
function M.task_inertia(J, Mq)
  return mat.zeros(2, 2)
end

--- The dynamically consistent inverse: Jbar = M^-1 J^T Lambda.
---@return osclab.Mat    Jbar (n x m)
function M.dynamically_consistent_inverse(J, Mq, Lambda)
  return mat.zeros(3, 2)
end

--- The null-space projector for torques: N^T = I - J^T Jbar^T.
---@return osclab.Mat    N^T (n x n)
function M.null_space_projector(J, Jbar)
  return mat.zeros(3, 3)
end

--- Task control plus posture control in the null space:
---   F* = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x)
---   F  = Lambda F* + mu + p,  mu = Jbar^T C qd - Lambda Jdot qd,  p = Jbar^T g
---   tau0 = M (Kp0 (q_p - q) - Kv0 qd) + g
---   tau  = J^T F + N^T tau0
---@param ctx osclab.Context  ctx.q, ctx.qd, ctx.x, ctx.xdot, ctx.x_d, ctx.xd_d, ctx.xdd_d, ctx.M,
---   ctx.Cqd, ctx.g, ctx.J, ctx.Jdqd; ctx.gains.kp, ctx.gains.kv (vectors of 2),
---   ctx.gains.posture (q_p, vector of 3), ctx.gains.posture_kp, ctx.gains.posture_kv (numbers)
---@return osclab.Vec tau     joint torques (3)
function M.redundant_controller(ctx)
  -- Hint: build Lambda, Jbar and N^T with the three functions above (not ctx.Lambda).
  return vec{ 0, 0, 0 }
end

return M
