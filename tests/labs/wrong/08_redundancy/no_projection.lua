-- expect-score: 6
-- expect-failed: the tip holds while the posture moves
-- expect-failed: the posture settles where N^T M (q_p - q) = 0
-- expect-failed: the tip follows the closed form while the posture settles
-- expect-failed: set point elsewhere with other gains (hidden)
-- expect-failed: the circle is tracked with posture control
-- expect-failed: another circle, another posture (hidden)
-- Mistake: the posture torque is added unprojected: tau = J^T F + tau0.
-- (The posture check also wants the reference's final pose, which a pushed-off tip does not reach.)
-- Why these checks: the three functions are right, but tau0 now pushes the tip.
local M = {}

--- Lambda = (J M^-1 J^T)^-1, the inertia felt at the tip (m x m).
function M.task_inertia(J, Mq)
  return (J * Mq:solve(J:transpose())):inverse()
end

--- Jbar = M^-1 J^T Lambda, the mass-weighted right inverse of J (n x m).
function M.dynamically_consistent_inverse(J, Mq, Lambda)
  return Mq:solve(J:transpose()) * Lambda
end

--- N^T = I - J^T Jbar^T: torques N^T tau0 cause no task acceleration (n x n).
function M.null_space_projector(J, Jbar)
  local _, n = J:size()    -- rows, columns
  return mat.identity(n) - J:transpose() * Jbar:transpose()
end

--- tau = J^T (Lambda F* + mu + p) + N^T tau0,
--- F* = xdd_d + Kv (xd_d - xdot) + Kp (x_d - x), mu = Jbar^T C qd - Lambda Jdot qd, p = Jbar^T g,
--- tau0 = M (Kp0 (q_p - q) - Kv0 qd) + g.
function M.redundant_controller(ctx)
  local J, Mq, G = ctx.J, ctx.M, ctx.gains
  local Lambda = M.task_inertia(J, Mq)
  local Jbar = M.dynamically_consistent_inverse(J, Mq, Lambda)
  local NT = M.null_space_projector(J, Jbar)
  local JbarT = Jbar:transpose()
  local Fstar = ctx.xdd_d + G.kv:cmul(ctx.xd_d - ctx.xdot) + G.kp:cmul(ctx.x_d - ctx.x)
  local F = Lambda * Fstar + JbarT * ctx.Cqd - Lambda * ctx.Jdqd + JbarT * ctx.g
  local tau0 = Mq * (G.posture_kp * (G.posture - ctx.q) - G.posture_kv * ctx.qd) + ctx.g
  return J:transpose() * F + tau0
end

return M
