-- expect-score: 1
-- expect-failed: exact model: the error follows e'' + kv e' + kp e = 0
-- expect-failed: exact model: closed form for another step and other gains
-- expect-failed: exact model: tracks the quintic move
-- expect-failed: wrong spring: steady-state error m_hat kp e = (q - q_hat) x^3
-- expect-failed: wrong spring and damper: steady-state error elsewhere
-- expect-failed: big enough gains: the error falls like 1/kp
-- Mistake: alpha is left out: f = f' + beta, as if the mass were 1 kg.
-- Why these checks: with m = 2 kg the servo acts at half strength: the closed forms and the
--  tracking fail, and so does every predicted wrong-spring error (it scales with 1/m_hat); a
--  wrong mass still leaves no steady-state error, because beta is still right.
local M = {}

function M.alpha_beta(ctx)
  local g = ctx.gains
  local x, xd = ctx.q[1], ctx.qd[1]
  local e, ed = ctx.q_d[1] - x, ctx.qd_d[1] - xd
  local f_servo = ctx.qdd_d[1] + g.kv * ed + g.kp * e
  return vec{ f_servo + g.b * xd + g.q * x ^ 3 }
end

return M
