-- Reference solution of lab 09: operational space control of the 6-D pose of a 6-joint arm
-- (Khatib 1987), the orientation error as the rotation vector of R_d R^T.
local M = {}

--- The skew-symmetric part's vector: vee(R - R^T) = 2 sin(theta) u for R = exp(theta u).
local function vee_of_difference(R)
  return vec{ R[3][2] - R[2][3], R[1][3] - R[3][1], R[2][1] - R[1][2] }
end

--- Rodrigues: exp([w]x) = I + sin(theta) [u]x + (1 - cos(theta)) [u]x^2, theta = |w|, u = w / theta.
function M.exp_map(w)
  local theta = w:norm()
  if theta == 0 then return mat.identity(3) end
  local u = w / theta
  local K = mat{ { 0, -u[3], u[2] }, { u[3], 0, -u[1] }, { -u[2], u[1], 0 } }
  return mat.identity(3) + math.sin(theta) * K + (1 - math.cos(theta)) * (K * K)
end

--- The rotation vector theta u of R (theta in [0, pi]): the inverse of exp_map.
--- theta = atan2(|vee(R - R^T)| / 2, (trace R - 1) / 2); away from pi, theta u = theta / (2 sin theta)
--- vee(R - R^T), with theta / sin(theta) = 1 + theta^2 / 6 + ... = 1 to rounding below 1e-8 rad; near
--- pi that vanishes, and u comes from the symmetric part (R + R^T) / 2 - cos(theta) I = (1 - cos theta) u u^T.
function M.log_map(R)
  local w = vee_of_difference(R)
  local s, c = w:norm() / 2, (R:trace() - 1) / 2
  local theta = math.atan(s, c)
  if c > -0.9 then
    local k = s > 1e-8 and theta / s or 1
    return 0.5 * k * w
  end
  local B = (R + R:transpose()) / 2 - c * mat.identity(3)
  local i = 1
  for j = 2, 3 do if B[j][j] > B[i][i] then i = j end end
  local u = vec{ B[1][i], B[2][i], B[3][i] }
  u = u / u:norm()
  if u:dot(w) < 0 then u = -u end    -- w = 2 sin(theta) u with sin(theta) >= 0
  return theta * u
end

--- e_o = log(R_d R^T): the rotation, in the base frame, that takes R to R_d.
function M.orientation_error(R_d, R)
  return M.log_map(R_d * R:transpose())
end

--- F* = xdd_d + Kv (xd_d - xdot) + Kp e, e = (p_d - p, log(R_d R^T)), R_d = exp(x_d[4..6]);
--- Jbar^T = Lambda J M^-1, mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g;
--- F = Lambda F* + mu + p, tau = J^T F.
function M.pose_controller(ctx)
  local G = ctx.gains
  local xd = ctx.x_d
  local R_d = M.exp_map(vec{ xd[4], xd[5], xd[6] })
  local eo = M.orientation_error(R_d, ctx.R)
  local e = vec{ xd[1] - ctx.x[1], xd[2] - ctx.x[2], xd[3] - ctx.x[3], eo[1], eo[2], eo[3] }
  local Fstar = ctx.xdd_d + G.kv:cmul(ctx.xd_d - ctx.xdot) + G.kp:cmul(e)
  local J, Lambda = ctx.J, ctx.Lambda
  local JbarT = Lambda * J * ctx.M:inverse()
  local F = Lambda * Fstar + JbarT * ctx.Cqd - Lambda * ctx.Jdqd + JbarT * ctx.g
  return J:transpose() * F
end

return M
