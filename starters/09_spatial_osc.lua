-- Lab 09 starter: spatial operational space control of the UR5e's pose
-- (handout: docs/labs/09_spatial_osc.md). Copy this file, fill in the four functions, and run
--   osclab labs/09_spatial_osc.lua --solution my09.lua
-- Vectors: vec{a, b, c}, v[i], v:norm(), v:dot(w), v:cross(w), v:cmul(w) (element-wise), s * v;
-- matrices: mat{{...}, ...}, A[i][j], A * B, A:transpose(), A:inverse(), A:solve(B) (= A^-1 B),
-- A:trace(), mat.identity(n). math.atan(y, x) is atan2.
local M = {}

--- The exponential map of SO(3), Rodrigues' formula: with theta = |w| and u = w / theta,
---   exp([w]x) = I + sin(theta) [u]x + (1 - cos(theta)) [u]x^2,   [u]x = {{0, -u3, u2}, {u3, 0, -u1}, {-u2, u1, 0}}
--- (and I for w = 0).
---@param w osclab.Vec   rotation vector (3): axis times angle [rad]
---@return osclab.Mat    the rotation matrix R (3 x 3)
function M.exp_map(w)
  return mat.identity(3)
end

--- The logarithm of SO(3), the inverse of exp_map: the rotation vector theta u of R, theta in [0, pi].
--- Hint: vee(R - R^T) = (R32 - R23, R13 - R31, R21 - R12) = 2 sin(theta) u and trace R = 1 + 2 cos(theta).
--- Take theta with atan2, not acos. Two places need care (the handout says why):
---  - theta near 0: theta / sin(theta) -> 1 (use its series), so log(I) = 0, not NaN;
---  - theta near pi: sin(theta) -> 0 and vee(R - R^T) vanishes; take u from the symmetric part
---    (R + R^T) / 2 - cos(theta) I = (1 - cos(theta)) u u^T (its largest column), its sign from vee(R - R^T).
---@param R osclab.Mat   a rotation matrix (3 x 3)
---@return osclab.Vec    theta u (3)
function M.log_map(R)
  return vec{ 0, 0, 0 }
end

--- The orientation error e_o = log(R_d R^T): the rotation, in the base frame, that takes R to R_d.
---@param R_d osclab.Mat  desired orientation (3 x 3)
---@param R osclab.Mat    the flange's orientation (3 x 3)
---@return osclab.Vec     e_o (3)
function M.orientation_error(R_d, R)
  return vec{ 0, 0, 0 }
end

--- Operational space control of the 6-D pose (rows: position, then orientation):
---   e  = (p_d - p, log(R_d R^T)),  p = ctx.x[1..3], R = ctx.R, p_d = ctx.x_d[1..3], R_d = exp(ctx.x_d[4..6])
---   F* = xdd_d + Kv (xd_d - xdot) + Kp e      (xdot = (v, omega) = J qd)
---   Jbar^T = Lambda J M^-1,  mu = Jbar^T C qd - Lambda Jdot qd,  p = Jbar^T g
---   F  = Lambda F* + mu + p,   tau = J^T F
---@param ctx osclab.Context  ctx.x, ctx.xdot, ctx.x_d, ctx.xd_d, ctx.xdd_d, ctx.R, ctx.M, ctx.Cqd,
---   ctx.g, ctx.J, ctx.Jdqd, ctx.Lambda; ctx.gains.kp, ctx.gains.kv (vectors of 6)
---@return osclab.Vec tau     joint torques (6)
function M.pose_controller(ctx)
  -- Hint: build R_d with your exp_map and e_o with your orientation_error.
  return vec{ 0, 0, 0, 0, 0, 0 }
end

return M
