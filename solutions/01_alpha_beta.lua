-- Reference solution of lab 01 (docs/labs/01_alpha_beta.md): alpha-beta partitioning of the
-- nonlinear spring-mass-damper m xdd + b xd + q x^3 = f (lecture notes, section 1).
local M = {}

--- f = alpha f' + beta,  alpha = m_hat,  beta = b_hat xd + q_hat x^3,
--- f' = xdd_d + kv (xd_d - xd) + kp (x_d - x).
--- With an exact model the error obeys e'' + kv e' + kp e = 0.
function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = ctx.q_d[1] - x, ctx.qd_d[1] - xd
  local f_servo = ctx.qdd_d[1] + g.kv * ed + g.kp * e   -- f': the servo's acceleration command
  local alpha = g.m                                     -- the model's mass
  local beta = g.b * xd + g.q * x ^ 3                   -- the model's damper and spring
  return vec{ alpha * f_servo + beta }
end

return M
