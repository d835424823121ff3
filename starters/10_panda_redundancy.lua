-- Lab 10 starter: redundancy on the 7-joint Panda (handout: docs/labs/10_panda_redundancy.md).
-- Copy this file, fill in the six functions, and run
--   osclab labs/10_panda_redundancy.lua --solution my10.lua
-- Matrices: A * B, A:transpose(), A:inverse(), A:solve(B) (= A^-1 B), mat.identity(n),
-- mat.zeros(r, c), A:size() (rows, columns), A[i][j] = x; vectors: v[i], #v, vec.zeros(n),
-- a:cmul(b) (element-wise product, for gains given per row).
local M = {}

--- The selection matrix of the controlled task directions.
---@param directions osclab.Vec  6 entries: 1 for a row of the pose task that is controlled, 0 for
---   one left free (rows: x, y, z, then rotations about x, y, z)
---@return osclab.Mat            S (k x 6, k = the number of 1s): row r of S is the unit row
---   vector of the r-th controlled direction, so S x picks the controlled entries of x in order
function M.selection_matrix(directions)
  return mat.zeros(6, 6)
end

--- Task-space inertia: Lambda = (J M^-1 J^T)^-1.
---@param J osclab.Mat   task Jacobian (k x 7): the pose Jacobian, or the rows S J
---@param Mq osclab.Mat  joint-space mass matrix (7 x 7)
---@return osclab.Mat    Lambda (k x k)
function M.task_inertia(J, Mq)
  return mat.zeros(6, 6)
end

--- The dynamically consistent inverse: Jbar = M^-1 J^T Lambda.
---@return osclab.Mat    Jbar (7 x k)
function M.dynamically_consistent_inverse(J, Mq, Lambda)
  return mat.zeros(7, 6)
end

--- The null-space projector for torques: N^T = I - J^T Jbar^T.
---@return osclab.Mat    N^T (7 x 7)
function M.null_space_projector(J, Jbar)
  return mat.zeros(7, 7)
end

--- The gradient of the joint-limit potential
---   H(q) = sum_i (u_i - l_i)^2 / (4 (u_i - q_i) (q_i - l_i))
--- (1 per joint at mid-range, without bound at either limit).
---@param q osclab.Vec      joint angles (7)
---@param lower osclab.Vec  l, the joints' lower limits (7)
---@param upper osclab.Vec  u, the joints' upper limits (7)
---@return osclab.Vec       dH/dq (7)
function M.limit_gradient(q, lower, upper)
  return vec.zeros(7)
end

--- The pose task on its selected rows, with posture and joint-limit terms in the null space:
---   S = selection_matrix(directions),  Js = S J
---   F* = S (xdd_d + Kv (xd_d - xdot) + Kp e)
---   F  = Lambda (F* - S Jdot qd) + Jbar^T (C qd + g)           (Lambda, Jbar of Js)
---   tau0 = M (Kp0 (q_p - q) - Kv0 qd - k grad H(q)) + C qd + g
---   tau  = Js^T F + N^T tau0
---@param ctx osclab.Context  ctx.q, ctx.qd, ctx.xdot, ctx.x_d, ctx.xd_d, ctx.xdd_d, ctx.M, ctx.Cqd,
---   ctx.g, ctx.J (6 x 7), ctx.Jdqd; ctx.gains.kp, ctx.gains.kv (vectors of 6),
---   ctx.gains.directions (vector of 6), ctx.gains.posture (q_p, vector of 7),
---   ctx.gains.posture_kp, ctx.gains.posture_kv, ctx.gains.limit_k (numbers),
---   ctx.gains.lower, ctx.gains.upper (the joint ranges, vectors of 7)
---@param e osclab.Vec        the pose error (6): x_d - x for the position, the rotation vector
---   log(R_d R^T) for the orientation (computed for you; lab 09 is where you build it)
---@return osclab.Vec tau     joint torques (7)
function M.redundant_controller(ctx, e)
  -- Hint: build S, Lambda, Jbar and N^T with the functions above (not ctx.Lambda).
  return vec.zeros(7)
end

return M
